// SPDX-License-Identifier: MIT
// A sphere's wall contacts (base plane, tube) keep tangential history exactly as long as they
// touch: the gather clears a slot only where its flag says it may hold values, so a flag that
// is not set with the values would leave stale history behind (and in checkpoints).
#include <catch2/catch.hpp>

#include "sim/world.h"

#include "fixtures.h"

using namespace pilelab;
using pilelab::sim::Vec3;
using pilelab::test::Ball;

namespace {

/// Counts the checkpoint records of wall `which` (there is one grain).
std::size_t wall_records(const sim::World& w, sim::Wall which) {
    std::size_t n = 0;
    for (const auto& k : w.contact_history().keys) n += k.id_b == sim::wall_body(which) ? 1 : 0;
    return n;
}

/// Runs an oblique bounce off one wall: steps while in contact, then until the grain is a
/// radius away. Returns the number of steps with a record of that wall.
std::size_t bounce(sim::World& w, sim::Wall which, const sim::ContactStore& store) {
    std::size_t with_record = 0;
    for (int s = 0; s < 20000; ++s) {
        w.step();
        const std::size_t n = wall_records(w, which);
        CHECK(n <= 1);
        with_record += n;
        if (n == 1) CHECK(store.has_values(0));
        if (with_record > 0 && n == 0) break; // it left the wall
    }
    // well after the bounce: no record, a zero slot
    for (int s = 0; s < 200; ++s) w.step();
    CHECK(wall_records(w, which) == 0);
    CHECK_FALSE(store.has_values(0));
    return with_record;
}

} // namespace

TEST_CASE("a sphere's wall history lives exactly as long as the wall contact",
          "[sim][contact][walls]") {
    const double r = 1e-3;
    std::vector<Ball> balls(1);
    for (int model = 0; model < 2; ++model) {
        const bool gamma = model == 1;
        SECTION(gamma ? "gamma law, base plane" : "restitution law, base plane") {
            balls[0].x = Vec3(0, 0, r + 1e-5);
            balls[0].v = Vec3(0.05, 0.02, -0.2);
            auto c = test::params(balls, 2000, 0.9, 0.5);
            if (gamma) {
                c.damping = sim::DampingModel::gamma;
                c.gamma_n = c.wall_gamma_n = 50;
                c.gamma_t = c.wall_gamma_t = 25;
            }
            sim::World w = test::make_world(balls, c, 0.0);
            w.set_gravity(0.0);
            w.prime();
            CHECK(bounce(w, sim::Wall::base, w.particles().base_contact) > 3);
            CHECK(w.particles().v[0].z() > 0);
        }
        SECTION(gamma ? "gamma law, tube" : "restitution law, tube") {
            const double R = 0.01;
            balls[0].x = Vec3(R - r - 1e-5, 0, 0.005);
            balls[0].v = Vec3(0.2, 0.05, 0.02);
            auto c = test::params(balls, 2000, 0.9, 0.5);
            if (gamma) {
                c.damping = sim::DampingModel::gamma;
                c.gamma_n = c.wall_gamma_n = 50;
                c.gamma_t = c.wall_gamma_t = 25;
            }
            sim::World w = test::make_world(balls, c, -1.0);
            w.set_gravity(0.0);
            w.tube().active = true;
            w.tube().radius = R;
            w.tube().rim_z = -0.5;
            w.prime();
            CHECK(bounce(w, sim::Wall::tube, w.particles().tube_contact) > 3);
            CHECK(w.particles().v[0].x() < 0);
        }
    }
}
