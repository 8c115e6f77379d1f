// How the replayer puts an image on the wire: "raw" decodes PNG/JPEG file
// bytes to mono8 / rgb8 / mono16 pixels, "png" encodes raw pixels as PNG.
// Shared with the in-process pipeline so both hand the trackers the same
// bytes.
#pragma once

#include <string>

#include "common/core/result.hpp"
#include "common/dataset/dataset.hpp"
#include "common/dataset/prefetch.hpp"

namespace omnislam::replay {

/// Converts `im` in place to `encoding` ("raw" | "png"). An error names the
/// problem (the caller names the source); the image is then unusable.
Status encode_for_wire(dataset::ImageEvent& im, const std::string& encoding);

/// Read-ahead that runs encode_for_wire on every image in `workers` threads
/// (the replayer and the in-process pipeline: the same bytes either way).
dataset::PrefetchOptions wire_prefetch_options(const std::string& encoding, int max_events = 16, int workers = 2);

}  // namespace omnislam::replay
