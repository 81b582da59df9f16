// SPDX-License-Identifier: MIT
// Mixture theory of physics.md section 4 (Man et al.): well-mixed contact probabilities, the
// effective inter-particle friction and the effective aspect ratio.
#pragma once

#include <vector>

namespace pilelab::calib {

/// Contact probabilities of a well-mixed mixture with number fractions x (normalised here):
/// P_ij = (2 - delta_ij) x_i x_j, in upper-triangle order (11, 12, ..., 1n, 22, ..., nn), the
/// order of sim::Observation::contact_fraction.
std::vector<double> contact_probabilities(const std::vector<double>& x);

/// Effective inter-particle friction mu_p = sum_{i <= j} mu_ij P_ij; mu is n x n row-major.
double effective_friction(const std::vector<double>& x, const std::vector<double>& mu);

/// Effective base friction of a mixture: the number-weighted mean of the species' mu_w (the
/// paper uses one mu_w for all species; this reduces to it).
double effective_base_friction(const std::vector<double>& x, const std::vector<double>& mu_w);

/// alpha_eff = alpha sqrt(1 / (mu_w + beta mu_p)), beta = 2 from earlier work (a fit parameter).
double effective_aspect_ratio(double alpha, double mu_w, double mu_p, double beta = 2.0);

/// The initial-packing correction under test in the paper: sqrt(f(phi_i)) alpha_eff with the
/// trial f(phi_i) = phi_i.
double packing_corrected_aspect_ratio(double alpha_eff, double phi_i);

} // namespace pilelab::calib
