// SPDX-License-Identifier: MIT
// Tilt test (physics.md 1): a cart on grain feet stands on a plate that is raised slowly until
// the cart slides at theta_s; mu = tan(theta_s). From a side-view video (or a folder of frames):
//  1. the plate angle in every frame: the plate is the darkest elongated blob, its pixels are
//     fitted with a line (cv::fitLine, DIST_HUBER);
//  2. the hinge: every plate line keeps a fixed distance from it, a linear least-squares problem;
//  3. every frame is rotated about the hinge so the plate is horizontal, and the cart is
//     tracked with the frame-0 template (TM_CCOEFF_NORMED, parabolic sub-pixel peak): its
//     displacement down the plate;
//  4. the onset: the constant-acceleration model d = A (t - t0)^2 (d = 0 before t0) is fitted to
//     the last frames at rest and the first frames of the slide (the same back-extrapolation as
//     sqrt(d) linear in t, without square roots of noisy small displacements); theta_s is the
//     plate angle at t0. The first frame where d exceeds a threshold for several frames gives an
//     upper bound (a threshold alone lags by a few frames).
// With an angle log (a phone inclinometer's CSV of time and angle) theta_s is the logged angle at
// the onset time instead. Protractor readings (CSV) are accepted as trials too; several trials
// give mean and sd.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace pilelab::vision {

struct TiltSettings {
    double fps = 0;                   ///< frame rate (1/s); 0 = the video's (a folder: 1)
    double protractor_offset_deg = 0; ///< subtracted from every angle (zero error, camera roll)
    double threshold_px = 1.5;        ///< threshold onset: displacement down the plate (px)
    int hold_frames = 3;              ///< ... exceeded in this many consecutive frames
    std::optional<cv::Rect> cart_box; ///< the cart in frame 0 (px); default: found automatically
    std::string angle_log;            ///< inclinometer CSV (time, angle); empty = the video's plate
    double angle_log_offset_s = 0;    ///< the log's time at the video's first frame (s)
    void validate() const;
};

struct TiltTrial {
    std::string source; ///< video, folder or "file:line" of a reading
    std::string kind;   ///< "video" | "reading"
    int frames = 0;
    double fps = 0;                 ///< frame rate used for times (1/s)
    std::vector<double> theta_deg;  ///< plate angle per frame (deg, after the offset)
    std::vector<double> slide_px;   ///< cart displacement down the plate per frame (px; NaN = lost)
    double theta_s_deg = 0;         ///< plate angle at the back-extrapolated onset (deg)
    double theta_threshold_deg = 0; ///< angle when the threshold fired: an upper bound (deg)
    double onset_frame = 0;         ///< fractional frame index of the onset
    double onset_time_s = 0;        ///< onset_frame / fps (s)
    double mu = 0;                  ///< tan(theta_s)
    cv::Point2d pivot_px;           ///< hinge in the image (px)
    double noise_px = 0;            ///< sd of the cart position at rest (px)
    std::string angle_source;       ///< "video" | "angle log" | "reading"
    double theta_video_deg = 0;     ///< the video's plate angle at the onset (deg)
    std::vector<std::string> warnings;
};

struct TiltSummary {
    int n = 0;
    double mean_theta_s_deg = 0, sd_theta_s_deg = 0; ///< sd: sample (n - 1); NaN for n = 1
    double mean_mu = 0, sd_mu = 0;                   ///< of tan(theta_s) per trial
};

/// Analyses a video file or a folder of frames (sorted by name). Throws VisionError naming the
/// input and the problem (unreadable, no plate, no cart, no slide, ...).
TiltTrial analyse_tilt(const std::string& video_or_folder, const TiltSettings& s);
/// The same on frames in memory (8-bit BGR or grey); `fps` <= 0 means 1.
TiltTrial analyse_tilt_frames(const std::vector<cv::Mat>& frames, double fps, const TiltSettings& s,
                              const std::string& name);
/// Protractor readings: a CSV with a header naming a theta_s_deg (or other "theta"/"angle")
/// column, or one angle per line (a second column is taken as the angle when there are two).
std::vector<TiltTrial> read_protractor_readings(const std::string& path, const TiltSettings& s);
/// An inclinometer's record of the plate angle (e.g. a phone lying on the plate).
struct AngleLog {
    std::vector<double> t_s, angle_deg; ///< increasing times (s), angles (deg)
};
/// Reads an angle log: rows of (time, angle), separated by commas, semicolons or tabs, an
/// optional header (the time column: a name with "time" or "t", in s or, with "ms", in
/// milliseconds; the angle column: the first name with angle, theta, tilt, incl, pitch, roll
/// or deg, else the column after the time), '#' comments. Throws VisionError naming the line.
AngleLog read_angle_log(const std::string& path);
/// Mean and sample sd over trials.
TiltSummary summarize(const std::vector<TiltTrial>& trials);

} // namespace pilelab::vision
