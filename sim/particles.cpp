// SPDX-License-Identifier: MIT
#include "sim/particles.h"

namespace pilelab::sim {

void Particles::resize(std::size_t n) {
    x.resize(n, Vec3::Zero());
    v.resize(n, Vec3::Zero());
    w.resize(n, Vec3::Zero());
    f.resize(n, Vec3::Zero());
    tq.resize(n, Vec3::Zero());
    r.resize(n, 0.0);
    inv_m.resize(n, 0.0);
    inv_m_contact.resize(n, 0.0);
    inv_inertia.resize(n, Vec3::Zero());
    q.resize(n, Quat::Identity());
    species.resize(n, 0);
    id.resize(n, 0);
    shape.resize(n, -1);
    m.resize(n, 0.0);
    inertia.resize(n, Vec3::Zero());
    base_contact.resize(n);
    tube_contact.resize(n);
}

namespace {
template <class T>
void apply(std::vector<T>& a, const std::vector<std::uint32_t>& perm, std::vector<T>& tmp) {
    tmp.assign(a.begin(), a.end());
    for (std::size_t k = 0; k < perm.size(); ++k) a[k] = tmp[perm[k]];
}
} // namespace

void Particles::permute(const std::vector<std::uint32_t>& perm) {
    std::vector<Vec3> t3;
    std::vector<double> t1;
    for (auto* a : {&x, &v, &w, &f, &tq, &inv_inertia, &inertia}) apply(*a, perm, t3);
    for (auto* a : {&r, &inv_m, &inv_m_contact, &m}) apply(*a, perm, t1);
    ContactStore tc;
    base_contact.permute(perm, tc);
    tube_contact.permute(perm, tc);
    std::vector<Quat> tqq;
    apply(q, perm, tqq);
    std::vector<std::uint8_t> ts;
    apply(species, perm, ts);
    std::vector<std::uint32_t> ti;
    apply(id, perm, ti);
    std::vector<std::int32_t> tsh;
    apply(shape, perm, tsh);
    rebuild_index_of_id();
}

void Particles::rebuild_index_of_id() {
    index_of_id.assign(size(), 0);
    for (std::size_t k = 0; k < size(); ++k) index_of_id[id[k]] = static_cast<std::uint32_t>(k);
}

} // namespace pilelab::sim
