// How the replayer puts an image on the wire: "raw" decodes PNG/JPEG file
// bytes to mono8 / rgb8 / mono16 pixels, "png" encodes raw pixels as PNG.
// Shared with the in-process pipeline so both hand the trackers the same
// bytes.
#pragma once

#include <string>

#include "common/core/result.hpp"
#include "common/dataset/dataset.hpp"

namespace omnislam::replay {

/// Converts `im` in place to `encoding` ("raw" | "png"). An error names the
/// problem (the caller names the source); the image is then unusable.
Status encode_for_wire(dataset::ImageEvent& im, const std::string& encoding);

}  // namespace omnislam::replay
