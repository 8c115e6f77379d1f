// msg::Image -> 8-bit grey cv::Mat, converted once: raw mono8 (no copy of the
// pixels beyond the message), rgb8 / bgr8 (cvtColor), mono16 (upper 8 bits),
// and compressed png / jpeg (common/image: the grey pixels cv::imdecode gives). The message is validated
// first (common/msg/validate.hpp); every error names `what` (the topic).
#pragma once

#include <string_view>

#include <opencv2/core.hpp>

#include "common/core/result.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::tracker_service {

/// The returned Mat may point into `image.data()` (mono8 with any step):
/// keep the message alive while using it, or clone.
Result<cv::Mat> decode_gray(const msg::Image& image, std::string_view what);

}  // namespace omnislam::tracker_service
