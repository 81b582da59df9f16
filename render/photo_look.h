// SPDX-License-Identifier: MIT
// The lab view's photo look (--look photo): grains coloured like the lab's materials with a
// colour of their own (glass beads light grey-green, river sand in brown-beige tones), and, on
// the rendered picture, a textured plate (brushed streaks and blotches), soft light falling off
// from a lamp above the pile, a touch of lens blur and sensor noise (read and shot noise). All
// deterministic: the same frame gives the same picture. The GL renderer draws the grains
// (shaded, with specular highlights and contact shadows); this file colours and finishes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "render/settings.h"

namespace pilelab::render {

/// Glass beads (species 0, Grain#1), river sand (species 1, Grain#2), then the defaults.
std::vector<Rgb> photo_species_colors();
/// The plate of the photo look: dark matte grey (contrasts light glass and brown sand).
Rgb photo_plate_color();

/// The colour of grain `grain` of `species` in the photo look: its species colour `base`
/// varied per grain (sand: a mix of three tones and +-12 % lightness; glass: +-4 %).
Rgb photo_grain_color(Rgb base, int species, std::size_t grain);

/// Finishes a rendered BGR picture whose background is the plain `plate` colour: plate texture
/// where the picture shows the plate, soft light, lens blur, sensor noise (seeded by `seed`).
void apply_photo_look(cv::Mat& bgr, Rgb plate, std::uint64_t seed);

} // namespace pilelab::render
