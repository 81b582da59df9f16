// SPDX-License-Identifier: MIT
// The sphere pipeline's gamma law (LAMMPS gran/hooke/history, no rolling resistance) on four
// touching pairs at once, one per lane of a 256-bit AVX2 register. sphere_gamma_avx2.cpp is the
// only file compiled with -mavx2; it includes no C++ library or Eigen header (an inline function
// compiled there could otherwise replace the baseline one in the whole program), and it is only
// called when the CPU has AVX2 (sphere_gamma_avx2_available).
//
// Bitwise: every lane performs the operations of the scalar law (sphere_contacts.cpp,
// ContactLaw<gamma, false>::force and tangential_force_gamma) in the same order; nothing is
// contracted (-ffp-contract=off, no FMA), and +, -, *, /, sqrt are correctly rounded in both
// forms, so the results are the scalar results. tests/sim/test_sphere_simd.cpp compares the two.
#pragma once

#include <cstddef>
#include <cstdint>

namespace pilelab::sim {

/// What the kernel reads and writes for one block of rows [a0, a1), whose pairs are
/// [row_begin[a0], row_begin[a1]). Arrays of Vec3 are passed as doubles (stride 3), the pair
/// constants with stride 4 (m_eff, c_n, c_t, mu), the slot and row records with stride 8
/// (force x, y, z, 0, torque x, y, z, 0), 32-byte aligned.
struct GammaBlock {
    std::size_t a0, a1;
    const std::uint32_t* row_begin;
    const std::uint32_t* first;
    const std::uint32_t* second;
    const std::uint32_t* rev_slot;
    const double* x;
    const double* v;
    const double* w;
    const double* r;
    const double* pair_const;
    double* xi;
    double* fn;
    std::uint8_t* active;
    double* slot; ///< per reverse slot: force on the first grain, torque on the second
    double* row;  ///< per mobile grain: the sums over its row (set here)
    /// scratch, indexed by pair (+ 3 spare): the pairs that pass the distance test
    std::uint32_t* cand_k;
    std::size_t n_mobile;
    double kn, kt, dt;
    bool full_lever;
    double max_ov, max_wall_ov; ///< in/out: largest overlaps (grain-grain, grain-fixed grain)
};

/// True if this CPU (and OS) runs AVX2 code.
bool sphere_gamma_avx2_available();
/// Use the kernel where the CPU has it (default true). Results are the same bits either way;
/// tests and bench_sphere (BENCH_SIMD=0) switch it off to compare.
bool& use_simd();
/// The narrow phase of one block of rows: the distance test four pairs at a time (the pairs
/// that pass are listed in cand_k from row_begin[a0] on), then the gamma law four
/// candidates at a time, across rows. A pair without force has its history and slot cleared
/// (once) as the scalar path does; each mobile row's sum is taken in partner order.
void sphere_gamma_avx2(GammaBlock& b);

/// The gather's sums for mobile grains [i0, i1): out[i - i0] (stride 8, as the records) =
/// 0 - (the slot forces of i's reverse row, in slot order) + its row force, and likewise the
/// torques with +; the scalar gather's order, so its bits.
void sphere_sums_avx2(const double* slot, const double* row, const std::uint32_t* rev_begin,
                      std::size_t i0, std::size_t i1, double* out);

} // namespace pilelab::sim
