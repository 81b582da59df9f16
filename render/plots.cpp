// SPDX-License-Identifier: MIT
#include "render/plots.h"
namespace pilelab::render {
std::vector<std::string> save_figure(const Figure&, const std::string&,
                                     const std::vector<std::string>&) {
    return {};
}
} // namespace pilelab::render
