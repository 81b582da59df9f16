// SPDX-License-Identifier: MIT
// The adaptive time step of sphero-polyhedra (time.dt_rule = "adaptive"; sim/README.md, "Time
// step"). A contact of N feature springs is N springs stiff, and a Voronoi column's contacts
// go from a few springs to 70 within 20 ms of the release, then back to 15-25 at rest: a fixed
// step sized for a guessed N is either too long (the run blows up) or too short (it costs).
//
// The bound. After each force evaluation the polyhedron pipeline gives omega2, an upper bound of
// the squared highest frequency of the linearised contact network (StepState::omega2_bound):
// with w_i = 1/m_i + r_i^2 / I_min,i (the largest inverse mass that a point within the bounding
// radius r_i of grain i can see, translation and rotation together) and n_ij the touching springs
// of grains i and j (K_n each; K_t = K_n / 2 < K_n),
//     omega^2 <= K_n max_i [ sum_j n_ij (w_i + sqrt(w_i w_j)) + n_i,wall w_i ],
// the block Gershgorin bound of M^-1/2 K M^-1/2 (each block's norm bounded by its spring sum).
// Velocity Verlet is stable for dt < 2 / omega; the step is a fraction of that:
//     dt <= fraction * 2 / sqrt(omega2),   and at most dt_max (t_c / 20, one spring of the
//     lightest pair: an impact keeps 20 steps per contact time).
//
// The ladder. Steps come from dt_max 2^(-level/8), level 0..max_level: the step shortens at
// once when the bound requires it, and lengthens one rung after the longer rung has been allowed
// for hold_steps steps in a row. Everything is integer state and comparisons of products (no
// libm), so a run is bitwise the same on any thread count and after a resume that restores
// (level, hold) and omega2.
#pragma once

#include <cmath>
#include <cstdint>

namespace pilelab::sim {

struct AdaptiveStep {
    static constexpr int rungs_per_octave = 8;
    static constexpr int max_level = 8 * 24; ///< dt_max / 2^24 at the shortest
    static constexpr int hold_steps = 16;

    double dt_max = 0;   ///< longest step (s)
    double fraction = 0; ///< of the velocity-Verlet limit 2 / omega (-)
    int level = 0;       ///< current rung
    int hold = 0;        ///< steps the next longer rung has been allowed in a row

    /// dt_max 2^(-k/8) (s): 2^(-j/8) for j = k mod 8 from a table, times 2^(-k/8) exactly.
    double rung(int k) const {
        static constexpr double frac[rungs_per_octave] = {
            1.0,
            0.91700404320467122, // 2^(-1/8)
            0.84089641525371454, // 2^(-2/8)
            0.77110541270397037, // 2^(-3/8)
            0.70710678118654757, // 2^(-4/8)
            0.64841977732550482, // 2^(-5/8)
            0.59460355750136051, // 2^(-6/8)
            0.54525386633262884, // 2^(-7/8)
        };
        return std::ldexp(dt_max * frac[k % rungs_per_octave], -(k / rungs_per_octave));
    }
    /// Whether a step dt is within the bound: (dt omega / 2)^2 <= fraction^2.
    bool allowed(double dt, double omega2) const {
        return 0.25 * dt * dt * omega2 <= fraction * fraction;
    }
    /// Shortens the rung until it is allowed (the state before a first step, so that the
    /// sample at the release reports the step that will be taken).
    void settle(double omega2) {
        while (level < max_level && !allowed(rung(level), omega2)) ++level;
    }
    /// The step to take next, from the bound of the last force evaluation (1/s^2; 0 = no
    /// contact). Advances the ladder's state.
    double next(double omega2) {
        if (!allowed(rung(level), omega2)) {
            settle(omega2);
            hold = 0;
        } else if (level > 0 && allowed(rung(level - 1), omega2)) {
            if (++hold >= hold_steps) {
                --level;
                hold = 0;
            }
        } else {
            hold = 0;
        }
        return rung(level);
    }
};

} // namespace pilelab::sim
