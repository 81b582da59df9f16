// SPDX-License-Identifier: MIT
#include "calib/mixture.h"

#include <cmath>
#include <numeric>
#include <stdexcept>

namespace pilelab::calib {

std::vector<double> contact_probabilities(const std::vector<double>& x) {
    const double total = std::accumulate(x.begin(), x.end(), 0.0);
    if (!(total > 0)) throw std::invalid_argument("number fractions must not all be zero");
    const std::size_t n = x.size();
    std::vector<double> p;
    p.reserve(n * (n + 1) / 2);
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i; j < n; ++j)
            p.push_back((i == j ? 1.0 : 2.0) * (x[i] / total) * (x[j] / total));
    return p;
}

double effective_friction(const std::vector<double>& x, const std::vector<double>& mu) {
    const std::size_t n = x.size();
    if (mu.size() != n * n) throw std::invalid_argument("mu must be n x n for n species");
    const auto p = contact_probabilities(x);
    double m = 0;
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i; j < n; ++j) m += mu[i * n + j] * p[k++];
    return m;
}

double effective_base_friction(const std::vector<double>& x, const std::vector<double>& mu_w) {
    if (mu_w.size() != x.size()) throw std::invalid_argument("one mu_w per species");
    const double total = std::accumulate(x.begin(), x.end(), 0.0);
    double m = 0;
    for (std::size_t i = 0; i < x.size(); ++i) m += x[i] / total * mu_w[i];
    return m;
}

double effective_aspect_ratio(double alpha, double mu_w, double mu_p, double beta) {
    const double s = mu_w + beta * mu_p;
    if (!(s > 0)) throw std::invalid_argument("mu_w + beta mu_p must be positive");
    return alpha * std::sqrt(1.0 / s);
}

double packing_corrected_aspect_ratio(double alpha_eff, double phi_i) {
    return std::sqrt(phi_i) * alpha_eff;
}

} // namespace pilelab::calib
