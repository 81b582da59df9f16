// SPDX-License-Identifier: MIT
#include "sim/contact_model.h"

#include <numeric>

namespace pilelab::sim {

void ContactRecords::sort() {
    std::vector<std::uint32_t> order(keys.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(),
              [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
    std::vector<ContactKey> k2(keys.size());
    std::vector<double> v2(values.size());
    for (std::size_t r = 0; r < order.size(); ++r) {
        k2[r] = keys[order[r]];
        std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(order[r] * history_width),
                    history_width, v2.begin() + static_cast<std::ptrdiff_t>(r * history_width));
    }
    keys.swap(k2);
    values.swap(v2);
}

} // namespace pilelab::sim
