// SPDX-License-Identifier: MIT
// Structure-of-arrays particle store. Mobile grains occupy indices [0, n_mobile), fixed grains
// (the rough base) [n_mobile, size()). Storage order changes when the grains are spatially
// re-sorted; `id` is the stable identity (0..size()-1) that files, contact history and every
// summation order refer to.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/contact_model.h"
#include "sim/types.h"

namespace pilelab::sim {

struct Particles {
    // hot: touched every step
    std::vector<Vec3> x;               ///< centre of mass (m)
    std::vector<Vec3> v;               ///< velocity (m/s)
    std::vector<Vec3> w;               ///< angular velocity, world frame (rad/s)
    std::vector<Vec3> f;               ///< force (N)
    std::vector<Vec3> tq;              ///< torque about the centre of mass, world frame (N m)
    std::vector<double> r;             ///< sphere radius, or bounding radius of a polyhedron (m)
    std::vector<double> inv_m;         ///< 1 / mass (1/kg); 0 for fixed grains
    std::vector<double> inv_m_contact; ///< 1/mass as contacts see it: 0 = infinite mass (1/kg)
    std::vector<Vec3> inv_inertia;     ///< 1 / principal moments (1/(kg m^2)); 0 for fixed grains
    // warm
    std::vector<Quat> q;               ///< orientation, body frame -> world frame
    std::vector<std::uint8_t> species; ///< species index
    std::vector<std::uint32_t> id;     ///< stable identity
    std::vector<std::int32_t> shape;   ///< -1 = sphere, else index into the shape table
    // cold
    std::vector<double> m;     ///< mass (kg), also for fixed grains
    std::vector<Vec3> inertia; ///< principal moments of inertia (kg m^2)
    /// Sphere grains own their wall contacts' history (slot = storage index; sphero-polyhedra
    /// keep one per vertex in PolyContacts): against the base plane and against the tube. Their
    /// flag is 1 while a slot may hold values (the gather clears only such slots).
    ContactStore base_contact, tube_contact;
    std::vector<std::uint32_t> index_of_id; ///< storage index of each stable id

    std::size_t n_mobile = 0;

    std::size_t size() const { return x.size(); }
    void resize(std::size_t n);
    /// Applies a permutation that keeps mobile grains before fixed ones: new index k holds old
    /// index perm[k].
    void permute(const std::vector<std::uint32_t>& perm);
    void rebuild_index_of_id();
};

} // namespace pilelab::sim
