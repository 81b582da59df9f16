// SPDX-License-Identifier: MIT
// Rendering a run file: pick the frames, frame one camera for all of them, draw, annotate, write
// PNGs (plus the lab view's JSON) and, for a time lapse, an MP4 through ffmpeg when it is on
// PATH. This is what `pilelab render` calls.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "render/gl_context.h"
#include "render/settings.h"

namespace pilelab::render {

struct FrameSelection {
    enum class Kind { index, last, all };
    Kind kind = Kind::last;
    std::size_t index = 0; ///< for Kind::index
};

struct OutputTarget {
    std::string path;       ///< a .png file, or a directory (time lapse: frame_0000.png ...)
    bool directory = false; ///< `path` names a directory
    bool mp4 = true;        ///< time lapse: also encode movie.mp4 with ffmpeg if available
    double fps = 10;        ///< MP4 frame rate (1/s)
};

struct JobReport {
    std::vector<std::string> images;   ///< PNGs written
    std::vector<std::string> sidecars; ///< lab-view JSON files written
    std::string mp4;                   ///< movie written ("" if none)
    std::string note;                  ///< e.g. why no MP4 was made
    GlInfo gl;
    std::size_t mesh_triangles = 0;
    double setup_s = 0;       ///< context, shaders, static geometry (s)
    double first_frame_s = 0; ///< first render() including shader JIT (s)
    double warm_frame_s = 0;  ///< mean render() of later frames (s; 0 if one frame)
    double png_write_s = 0;   ///< mean PNG encoding + writing per frame (s)
};

/// Renders `run_path`. Throws InputError for a missing file, a frame out of range or an output
/// that cannot be written; sim::SettingsError for invalid settings; GlError for GL failures.
JobReport render_run_file(const std::string& run_path, const FrameSelection& frames,
                          const OutputTarget& out, const RenderSettings& settings,
                          const std::function<void(std::size_t, std::size_t)>& progress = {});

/// The full path of `program` if it is an executable on PATH, else "".
std::string find_on_path(const std::string& program);

} // namespace pilelab::render
