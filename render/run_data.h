// SPDX-License-Identifier: MIT
// Reading the renderer's input from a pilelab run file through data::RunFileReader (and
// data::H5File for /static/shapes, which the reader does not cover yet).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "data/run_file.h"
#include "render/scene_data.h"

namespace pilelab::render {

class RunData {
public:
    /// Opens `path`; throws InputError if it does not exist or is not a pilelab run file.
    explicit RunData(const std::string& path);
    const std::string& path() const { return path_; }
    const SceneStatic& scene() const { return scene_; }
    std::size_t frame_count() const { return times_.size(); }
    const std::vector<double>& times_s() const { return times_; }
    /// Reads snapshot k into `io_frame` (reusing its storage). Throws InputError if k is out of
    /// range.
    void load_frame(std::size_t k, Frame& io_frame) const;

private:
    std::string path_;
    std::unique_ptr<data::RunFileReader> reader_;
    SceneStatic scene_;
    std::vector<double> times_;
};

/// Reads /static/shapes of an open run file; an empty table if the group does not exist.
ShapeTable read_shapes(data::H5File& f);
/// Writes `shapes` to /static/shapes (the layout read_shapes reads; for tests and tools).
void write_shapes(data::H5File& f, const ShapeTable& shapes);

} // namespace pilelab::render
