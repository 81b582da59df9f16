// SPDX-License-Identifier: MIT
// The HDF5 run file (layout: data/README.md). RunFileWriter is the sim::RunSink that writes it:
//   <out>.part   the file being written (input, provenance, scenario, static data, snapshots);
//   <out>.ckpt   the latest checkpoint, a complete standalone file written to a temporary name
//                and renamed, so a crash at any moment leaves a readable checkpoint;
//   <out>        appears only when the run has finished (the .part file renamed), with the
//                final checkpoint, time series and results; <out-stem>.xdmf opens it in ParaView.
// RunFileReader reads finished files (and .part / .ckpt files) for info, render and resume.
//
// [poly] Sphero-polyhedra runs also hold their shapes, for renderers (S shapes, V vertices,
// F faces in all; body frame = centre of mass at the origin, principal axes; a grain's world
// vertices are x + R(q) v with x, q from the snapshots):
//   /static/shapes/vertex_offset       u32 [S+1]   shape s owns vertices [vo[s], vo[s+1])
//   /static/shapes/vertices_m          f64 [V,3]   body-frame core vertices (m)
//   /static/shapes/face_offset         u32 [S+1]   shape s owns faces [fo[s], fo[s+1])
//   /static/shapes/face_vertex_offset  u32 [F+1]   face f's loop is face_vertices[fvo[f], fvo[f+1])
//   /static/shapes/face_vertices       u32         vertex indices local to the shape, CCW seen
//                                                  from outside
//   /static/shapes/sphero_radius_m     f64 [S]     rounding radius R_s (m)
//   /static/shapes/face_normal         f64 [F,3]   outward unit normals (exact cutting planes)
//   /static/shapes/face_plane_offset_m f64 [F]     n . x on the face (m)
//   /static/shapes/volume_m3           f64 [S]     grain volume (m^3)
//   /static/shapes/inertia_per_density_m5 f64 [S,3] principal moments / density (m^5)
//   /static/grains/shape               i32 [N]     shape index of each grain (-1 = sphere)
// The checkpoint adds /checkpoint/poly_pair_{ids,key,xi_m,fn_N} (feature springs by stable ids
// and poly::feature_key) and /checkpoint/poly_wall_{id,kind,vertex,xi_m,fn_N} (vertex springs;
// kind 0 = base, 1 = tube); the time series add springs, max_springs, max_wall_springs.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "data/h5.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace pilelab::data {

/// The configuration as the user gave it (after --set overrides), as text and as flat keys.
struct InputEcho {
    std::string config_toml;            ///< the effective configuration (after --set), for resume
    std::string text_as_written;        ///< the configuration file's text as the user wrote it
    std::vector<std::string> overrides; ///< the --set assignments, in order
    std::vector<std::pair<std::string, std::string>> flat; ///< "grains.diameter_m" -> "0.002"
};

struct Provenance {
    std::string version, git_revision, command_line, host, started_utc;
    std::uint64_t seed = 0;
    int threads = 1;
};

/// The current UTC time, ISO 8601 ("2026-12-13T13:40:00Z").
std::string utc_now();
/// Provenance of a run that starts now: version, git revision, host, UTC time, the command line,
/// the seed and the OpenMP thread count.
Provenance current_provenance(const std::string& command_line, std::uint64_t seed);

struct RunHeader {
    InputEcho input;
    Provenance provenance;
    const sim::Scenario* scenario = nullptr;
    sim::FillReport fill;
    std::string packing_source;
};

class RunFileWriter final : public sim::RunSink {
public:
    /// Starts `path`.part with the header and the static data of the world at the release.
    RunFileWriter(std::string path, const RunHeader& header, const sim::World& w0);
    /// Continues an interrupted run: reads `path`.ckpt into `state` and reopens (or, if damaged,
    /// recreates) `path`.part, dropping snapshots written after the checkpoint.
    static RunFileWriter resume(std::string path, sim::RunState& state, std::string* warning);
    ~RunFileWriter() override;
    RunFileWriter(RunFileWriter&&) noexcept;
    RunFileWriter& operator=(RunFileWriter&&) = delete;
    RunFileWriter(const RunFileWriter&) = delete;
    RunFileWriter& operator=(const RunFileWriter&) = delete;

    void observe(const sim::Observation&) override {}
    void snapshot(const sim::Snapshot& s) override;
    void checkpoint(const sim::RunState& st) override;
    void finish(const sim::RunResult& r) override;
    /// Marks `path`.part as failed (status "failed", /failure attributes) and closes it; the
    /// checkpoint is left as it was.
    void fail(const sim::RunFailure& f) override;

    const std::string& path() const { return path_; }
    std::string part_path() const { return path_ + ".part"; }
    std::string checkpoint_path() const { return path_ + ".ckpt"; }

private:
    explicit RunFileWriter(std::string path);
    std::string path_;
    std::optional<H5File> part_;
    std::size_t n_grains_ = 0;
};

/// The paths a run writes (for tools that look for them).
inline std::string part_path(const std::string& out) {
    return out + ".part";
}
inline std::string checkpoint_path(const std::string& out) {
    return out + ".ckpt";
}
std::string xdmf_path(const std::string& out);
/// The checkpoint of a fill that has not finished: run.h5.fill.ckpt.
inline std::string fill_checkpoint_path(const std::string& out) {
    return out + ".fill.ckpt";
}

/// A checkpoint of the fill (pour) of a run: the configuration, the settling world, the fill's
/// state. Written to a temporary name and renamed, like the run's checkpoints.
struct FillCheckpoint {
    std::string config_toml;
    sim::WorldState world;
    sim::FillState fill;
};
void write_fill_checkpoint(const std::string& path, const std::string& config_toml,
                           const std::vector<std::string>& species_names,
                           const sim::WorldState& world, const sim::FillState& fill);
/// Sizes and indices checked as for a run's checkpoint; H5Error naming what is wrong.
FillCheckpoint read_fill_checkpoint(const std::string& path);

/// Reads a run file. Every read checks sizes and shapes against the file's own header
/// (/static grain counts, species, shapes) and throws H5Error naming the object: a damaged or
/// foreign file is refused, never read past a buffer.
class RunFileReader {
public:
    explicit RunFileReader(const std::string& path);
    const std::string& path() const { return f_.path(); }
    H5File& file() { return f_; }
    std::string status() const; ///< "running", "complete", "checkpoint", "failed"
    /// Checks what every reader relies on against the file's own header, without reading the
    /// snapshots' values: the grains' radii (positive), species (< the run's species) and shapes,
    /// the fixed grains, the shape table, and every snapshot dataset's shape (S x N x columns)
    /// with finite, non-decreasing times. Throws H5Error naming the dataset.
    void validate() const;
    std::string config_toml() const;
    /// Results as name -> value (SI); radii_8 is returned by radii_8().
    std::map<std::string, double> results() const;
    std::vector<double> radii_8() const;
    std::map<std::string, std::string> provenance() const;
    std::map<std::string, double> scenario_numbers() const;
    /// Grain statistics the scenario was resolved from (for resume).
    sim::GrainStats grain_stats() const;
    std::size_t snapshot_count() const;
    std::vector<double> snapshot_times() const;
    /// Mobile grains of snapshot k: positions (m), orientations (w, x, y, z).
    std::vector<sim::Vec3> snapshot_positions(std::size_t k) const;
    std::vector<sim::Quat> snapshot_orientations(std::size_t k) const;
    std::vector<double> grain_radii() const;
    /// [poly] The shapes of a polyhedra run (null for spheres): /static/shapes (layout above).
    std::shared_ptr<const sim::poly::ShapeTable> shapes() const;
    /// Shape index of each mobile grain (-1 = sphere), id order.
    std::vector<std::int32_t> grain_shapes() const;
    std::vector<std::uint8_t> grain_species() const;
    std::vector<sim::Vec3> fixed_positions() const;
    std::vector<double> fixed_radii() const;
    std::vector<std::string> species_names() const;
    /// One time-series column ("time_s", "r_front_m", ...).
    std::vector<double> series(const std::string& name) const;
    /// The latest checkpoint in the file.
    sim::RunState checkpoint() const;

private:
    /// Row k of a snapshot dataset, its shape checked against the header's grains.
    std::vector<double> snapshot_row(const std::string& dset, std::size_t k,
                                     std::size_t cols) const;
    mutable H5File f_;
};

/// Writes the XDMF sidecar that lets ParaView open the snapshots of `h5_path`.
void write_xdmf(const std::string& h5_path, const std::string& xdmf_out);

/// Writes `content` to `path` atomically (temporary file in the same folder, then rename).
void write_text_atomic(const std::string& path, const std::string& content);

} // namespace pilelab::data
