// SPDX-License-Identifier: MIT
// Render settings: defaults, validation and resolution of the automatic choices.
#include "render/settings.h"

#include <algorithm>
#include <cmath>

#include "render/photo_look.h"

namespace pilelab::render {

const char* to_string(Cut c) {
    switch (c) {
    case Cut::automatic:
        return "auto";
    case Cut::none:
        return "none";
    case Cut::quarter:
        return "quarter";
    case Cut::half:
        return "half";
    }
    return "?";
}

const char* to_string(View v) {
    switch (v) {
    case View::iso:
        return "iso";
    case View::top:
        return "top";
    case View::side:
        return "side";
    case View::lab:
        return "lab";
    case View::custom:
        return "custom";
    }
    return "?";
}

const char* to_string(Look l) {
    return l == Look::photo ? "photo" : "plain";
}

const char* to_string(Projection p) {
    switch (p) {
    case Projection::automatic:
        return "auto";
    case Projection::orthographic:
        return "ortho";
    case Projection::perspective:
        return "persp";
    }
    return "?";
}

std::vector<Rgb> default_species_colors() {
    return {{214, 39, 40}, {255, 215, 0},   {31, 119, 180},  {44, 160, 44},  {148, 103, 189},
            {140, 86, 75}, {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
}

void RenderSettings::validate() const {
    using sim::SettingsError;
    if (width_px < 16 || height_px < 16 || width_px > 8192 || height_px > 8192)
        throw SettingsError("--size", "image size " + std::to_string(width_px) + "x" +
                                          std::to_string(height_px) +
                                          " px is outside 16..8192 px per side");
    if (antialias == Antialias::ssaa2 && (width_px > 4096 || height_px > 4096))
        throw SettingsError("--aa", "ssaa2 renders at twice the size; use at most 4096 px per "
                                    "side");
    if (species_colors.empty()) throw SettingsError("--colors", "needs at least one colour");
    if (!(fov_y_deg > 1 && fov_y_deg < 120))
        throw SettingsError("--fov", "field of view must be in (1, 120) degrees");
    if (!(frame_percentile > 50 && frame_percentile <= 100))
        throw SettingsError("--frame-percentile", "must be in (50, 100] %");
    if (!(margin >= 1 && margin < 3)) throw SettingsError("--margin", "must be in [1, 3)");
    if (!(lab_px_per_mm >= 0) || !std::isfinite(lab_px_per_mm))
        throw SettingsError("--px-per-mm", "must be >= 0 (0 = fit the pile)");
    if (!(ao_radius_d > 0 && ao_radius_d < 10))
        throw SettingsError("--ao-radius", "must be in (0, 10) grain diameters");
    if (view == View::custom) {
        if (!(custom_dir.norm() > 1e-9) || !custom_dir.allFinite())
            throw SettingsError("--camera-dir", "must be a non-zero direction");
        if (!(custom_up.norm() > 1e-9) || custom_dir.normalized().cross(custom_up).norm() < 1e-6)
            throw SettingsError("--camera-up", "must not be parallel to --camera-dir");
    }
    if (view == View::lab && projection == Projection::perspective)
        throw SettingsError("--projection", "the lab view is orthographic by definition");
    if (look == Look::photo && view != View::lab)
        throw SettingsError("--look", "photo is the lab view's look: use it with --view lab");
}

RenderSettings resolved(const RenderSettings& s) {
    RenderSettings r = s;
    if (r.cut == Cut::automatic) {
        switch (r.view) {
        case View::iso:
        case View::custom:
            r.cut = Cut::quarter;
            break;
        case View::side:
            r.cut = Cut::half;
            break;
        case View::top:
        case View::lab:
            r.cut = Cut::none;
            break;
        }
    }
    if (r.projection == Projection::automatic)
        r.projection = (r.view == View::iso || r.view == View::custom) ? Projection::perspective
                                                                       : Projection::orthographic;
    if (r.base_grains == BaseGrains::automatic)
        r.base_grains = r.view == View::lab ? BaseGrains::hide : BaseGrains::show;
    if (r.view == View::lab) {
        r.time_label = false;
        r.scale_bar = true;
    }
    if (r.look == Look::photo) {
        // nothing clipped: frame every grain, outliers included, with a little room around
        r.frame_percentile = 100;
        r.margin = std::max(r.margin, 1.08);
        if (r.species_colors == default_species_colors()) r.species_colors = photo_species_colors();
        if (r.lab_background == RenderSettings{}.lab_background)
            r.lab_background = photo_plate_color();
    }
    return r;
}

} // namespace pilelab::render
