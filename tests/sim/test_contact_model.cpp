// SPDX-License-Identifier: MIT
// The composed contact model (sim/contact_model.h): its history schema, stores and records, the
// run-time choice of the law, and the law against hand calculations of physics.md 2.2.
#include <cmath>
#include <set>
#include <string>

#include <catch2/catch.hpp>

#include "sim/contact_model.h"

using namespace pilelab::sim;

TEST_CASE("the history schema: widths add up, names unique, a store row round-trips in order",
          "[sim][contact]") {
    std::size_t width = 0;
    std::set<std::string> names;
    for (const HistoryField& f : history_schema) {
        width += static_cast<std::size_t>(f.width);
        names.insert(f.file);
    }
    CHECK(width == history_width);
    CHECK(names.size() == history_schema.size());

    ContactStore s;
    s.assign(3);
    s.xi[1] = Vec3(1, 2, 3);
    s.fn[1] = 4;
    s.mr[1] = Vec3(5, 6, 7);
    double row[history_width];
    s.get(1, row);
    // schema order: xi (3), fn (1), mr (3)
    for (std::size_t k = 0; k < history_width; ++k) CHECK(row[k] == static_cast<double>(k + 1));
    ContactStore t;
    t.assign(2);
    t.set(0, row);
    CHECK(t.xi[0] == s.xi[1]);
    CHECK(t.fn[0] == s.fn[1]);
    CHECK(t.mr[0] == s.mr[1]);
    t.active[0] = 2;
    t.clear(0);
    CHECK(t.xi[0].norm() == 0.0);
    CHECK(t.fn[0] == 0.0);
    CHECK(t.mr[0].norm() == 0.0);
    CHECK(t.active[0] == 0);
}

TEST_CASE("contact records sort by (id_a, id_b, feature) and keep each row's values",
          "[sim][contact]") {
    ContactStore s;
    s.assign(4);
    const ContactKey keys[] = {{3, wall_body(Wall::base), 0}, {3, 7, 2}, {1, 9, 0}, {3, 7, 1}};
    ContactRecords r;
    for (std::size_t k = 0; k < 4; ++k) {
        s.fn[k] = 10.0 * static_cast<double>(k);
        r.add(keys[k], s, k);
    }
    r.sort();
    REQUIRE(r.size() == 4);
    const ContactKey want[] = {{1, 9, 0}, {3, 7, 1}, {3, 7, 2}, {3, wall_body(Wall::base), 0}};
    const double fn[] = {20, 30, 10, 0};
    for (std::size_t k = 0; k < 4; ++k) {
        CHECK(r.keys[k] == want[k]);
        CHECK(r.values[k * history_width + 3] == fn[k]);
    }
    // walls are bodies above every grain id
    CHECK(is_wall_body(wall_body(Wall::tube)));
    CHECK(!is_wall_body(4'000'000'000u - 100u));
    ContactStore back;
    back.assign(1);
    r.put(1, back, 0);
    CHECK(back.fn[0] == 30);
    CHECK(back.active[0] == 1);
}

TEST_CASE("with_contact_law picks the law of the run's damping and rolling models",
          "[sim][contact]") {
    ContactParams c;
    auto which = [&] {
        return with_contact_law(c, []<class Law>() {
            return std::pair{Law::damping == DampingModel::gamma, Law::rolling};
        });
    };
    c.damping = DampingModel::restitution;
    c.rolling = RollingModel::none;
    CHECK(which() == std::pair{false, false});
    c.rolling = RollingModel::epsd;
    CHECK(which() == std::pair{false, true});
    c.damping = DampingModel::gamma;
    CHECK(which() == std::pair{true, true});
    c.rolling = RollingModel::none;
    CHECK(which() == std::pair{true, false});
}

TEST_CASE("the composed law: gamma form and a static restitution contact by hand",
          "[sim][contact]") {
    LawParams lp;
    lp.kn = 1000;
    lp.kt = 400;
    lp.zeta = 0.3;
    lp.gn = 50;
    lp.gt = 20;
    lp.dt = 1e-6;
    const Vec3 n(0, 0, 1);
    const double m = 2e-3, delta = 1e-4, mu = 0.5;
    {
        // LAMMPS hooke: F_n = K delta - m gamma_n v_n; tangential spring + dashpot below the cap
        using Law = ContactLaw<DampingModel::gamma, false>;
        const PairShared sh = Law::shared(lp, m, 1.0);
        CHECK(sh.c_n == Approx(m * lp.gn));
        Vec3 xi = Vec3::Zero();
        double fn_prev = 0;
        PointForce pf;
        const Vec3 vrel(0.01, 0, -0.02);
        REQUIRE(Law::force(lp, n, delta, vrel, sh, 0.0, mu, xi, fn_prev, pf));
        CHECK(pf.fn == Approx(lp.kn * delta + m * lp.gn * 0.02));
        CHECK(fn_prev == pf.fn);
        CHECK(pf.ft.x() == Approx(-(lp.kt * 0.01 * lp.dt + m * lp.gt * 0.01)));
        CHECK(pf.ft.z() == 0.0);
        CHECK(!Law::force(lp, n, -1e-9, vrel, sh, 0.0, mu, xi, fn_prev, pf)); // apart: no force
    }
    {
        // restitution model at rest (v = 0, a_n = 0, previous force = K delta): the window
        // average is the spring force, the dashpot estimate zero; N springs share the mass
        using Law = ContactLaw<DampingModel::restitution, false>;
        const PairShared one = Law::shared(lp, m, 1.0), four = Law::shared(lp, m, 4.0);
        CHECK(one.c_n == Approx(2 * lp.zeta * std::sqrt(lp.kn * m)));
        CHECK(four.c_n == one.c_n);
        CHECK(four.m_dash == Approx(m / 4));
        Vec3 xi = Vec3::Zero();
        double fn_prev = lp.kn * delta;
        PointForce pf;
        REQUIRE(Law::force(lp, n, delta, Vec3::Zero(), one, 0.0, mu, xi, fn_prev, pf));
        CHECK(pf.fn == Approx(lp.kn * delta));
        CHECK(pf.ft.norm() == 0.0);
        // sliding: the Coulomb cap mu |F_n|
        xi = Vec3(1.0, 0, 0); // far beyond mu F_n / K_t
        REQUIRE(Law::force(lp, n, delta, Vec3::Zero(), one, 0.0, mu, xi, fn_prev, pf));
        CHECK(pf.ft.norm() == Approx(mu * pf.fn));
        CHECK(xi.norm() == Approx(mu * pf.fn / lp.kt));
    }
}
