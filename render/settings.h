// SPDX-License-Identifier: MIT
// What to draw and how: plain settings structs with defaults. validate() throws
// sim::SettingsError naming the command-line option to change. Nothing here parses text; the
// command line (apps/cmd_render.cpp) fills these structs.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/gl_context.h"
#include "sim/types.h"

namespace pilelab::render {

/// Bad input that is the user's to fix: a missing run file, a frame out of range, an output path
/// that cannot be written. The message names the file or option.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Which grains are removed so the interior shows (by the grain's centre; fixed base grains are
/// never cut). automatic: quarter for iso and custom views, half for side, none for top and lab.
enum class Cut { automatic, none, quarter, half };
/// iso: perspective from (+x, +y, above) looking at the pile; top: from +z, image up = +y;
/// side: from +y, horizontal; lab: top-down orthographic calibrated image for vision/;
/// custom: the direction and up vector given in the settings.
enum class View { iso, top, side, lab, custom };
/// automatic: perspective for iso and custom, orthographic for top, side and lab.
enum class Projection { automatic, orthographic, perspective };
/// edge: a post-process blend across luma edges (the subpixel step of FXAA); ssaa2: render at
/// 2x2 the size and average.
enum class Antialias { none, edge, ssaa2 };
/// Fixed (rough-base) grains: automatic shows them except in the lab view.
enum class BaseGrains { automatic, show, hide };
/// plain: species colours on a plain background (the measurement's reference look); photo (lab
/// view only): glass-bead and sand colours varied per grain, a textured plate, soft light and
/// sensor noise, every grain in the frame (render/photo_look.h).
enum class Look { plain, photo };

const char* to_string(Cut c);
const char* to_string(View v);
const char* to_string(Projection p);
const char* to_string(Look l);

/// An 8-bit sRGB colour.
struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
    friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// The paper's palette: Grain#1 (species 0) red, Grain#2 (species 1) yellow, then tab10.
std::vector<Rgb> default_species_colors();

struct RenderSettings {
    int width_px = 1920;  ///< image width (px)
    int height_px = 1080; ///< image height (px)
    View view = View::iso;
    Projection projection = Projection::automatic;
    Cut cut = Cut::automatic;
    BaseGrains base_grains = BaseGrains::automatic;
    Antialias antialias = Antialias::edge;
    Look look = Look::plain;
    bool ambient_occlusion = true; ///< screen-space AO pass (contact darkening)
    bool shadows = true;           ///< shadow map from the key light
    bool scale_bar = true;         ///< scale bar (always drawn in the lab view)
    bool time_label = true;        ///< "t = 0.120 s" in the top-left corner (not in the lab view)
    GlBackend gl = GlBackend::osmesa;

    std::vector<Rgb> species_colors = default_species_colors(); ///< by species index
    Rgb fixed_color{196, 196, 196};                             ///< rough-base grains
    Rgb plate_color{236, 236, 236};                             ///< base plate
    Rgb background{255, 255, 255};                              ///< 3D views
    Rgb lab_background{30, 60, 110}; ///< lab view: plain, dark blue (contrasts red and yellow)

    double fov_y_deg = 30;          ///< perspective vertical field of view (deg)
    sim::Vec3 custom_dir{1, -1, 1}; ///< custom view: direction from the pile to the camera (-)
    sim::Vec3 custom_up{0, 0, 1};   ///< custom view: world direction shown as image up (-)
    double frame_percentile = 99.5; ///< framing ignores grains beyond this radius percentile (%)
    double margin = 1.06;           ///< framing margin around the pile (-)
    double lab_px_per_mm = 0;       ///< lab view scale (px/mm); 0 = fit the pile
    double ao_radius_d = 0.7;       ///< AO radius in median grain diameters (-)

    /// Throws sim::SettingsError naming the option ("--size", "--colors", ...).
    void validate() const;
};

/// Settings with every `automatic` replaced by the choice it stands for.
RenderSettings resolved(const RenderSettings& s);

/// True if a grain centred at `p_m` is removed by `cut` (which must be resolved).
inline bool is_cut(Cut cut, const sim::Vec3& p_m) {
    switch (cut) {
    case Cut::quarter:
        return p_m.x() > 0 && p_m.y() > 0;
    case Cut::half:
        return p_m.y() > 0;
    default:
        return false;
    }
}

} // namespace pilelab::render
