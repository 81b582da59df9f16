// SPDX-License-Identifier: MIT
#include "sim/world.h"

#include <omp.h>

#include "sim/parallel.h"
#include "sim/poly_contacts.h"

namespace pilelab::sim {

World::World() : contacts_(make_sphere_pipeline()) {}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

World::World(Particles particles, const ContactParams& contact, double base_z, double skin,
             double keep_gap)
    : contacts_(make_sphere_pipeline()) {
    s_.p = std::move(particles);
    s_.c = contact;
    s_.base_z = base_z;
    Particles& p = s_.p;
    const bool infinite_fixed = s_.c.damping == DampingModel::restitution;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const bool fixed = i >= p.n_mobile;
        p.inv_m_contact[i] = fixed && infinite_fixed ? 0.0 : 1.0 / p.m[i];
        if (fixed) {
            p.inv_m[i] = 0.0;
            p.inv_inertia[i].setZero();
            p.v[i].setZero();
            p.w[i].setZero();
        }
    }
    p.rebuild_index_of_id();
    s_.nl.configure(skin, keep_gap);
    contacts_->attach(s_);
}

void World::attach_polyhedra(std::unique_ptr<PolyContacts> contacts) {
    contacts->attach(s_);
    poly_ = contacts.get();
    contacts_ = std::move(contacts);
}

void World::set_tube_lift(double rim0, double speed, double t_start) {
    lift_rim0_ = rim0;
    lift_speed_ = speed;
    lift_t0_ = t_start;
    lifting_ = true;
    s_.tube.velocity = speed;
}

void World::restore_contacts(const ContactRecords& contacts, const StepStats& stats) {
    contacts_->restore(s_, contacts);
    s_.params_changed = true;
    s_.stats = stats;
    s_.rebuild_needed = false;
}

void World::prime() {
    s_.rebuild_needed = true;
    s_.vmax = contacts_->speed_bound(s_);
    broad_phase();
    narrow_phase();
    s_.priming = true;
    gather();
    s_.priming = false;
}

void World::step() {
    kick_drift();
    t_ += s_.c.dt;
    ++steps_;
    move_walls();
    broad_phase();
    narrow_phase();
    gather(); // includes the second half kick
}

void World::kick_drift() {
    ScopedTimer st(times_.kick_drift);
    contacts_->kick_drift(s_);
}

void World::move_walls() {
    if (lifting_) s_.tube.rim_z = lift_rim0_ + lift_speed_ * (t_ - lift_t0_);
}

void World::broad_phase() {
    ScopedTimer st(times_.broad_phase);
    contacts_->broad_phase(s_);
}

void World::narrow_phase() {
    ScopedTimer st(times_.narrow_phase);
    contacts_->narrow_phase(s_);
}

void World::gather() {
    ScopedTimer st(times_.gather);
    contacts_->gather(s_);
}

} // namespace pilelab::sim
