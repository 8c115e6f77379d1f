#include "services/tracker/image_decode.hpp"

#include <string>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "common/dataset/dataset.hpp"
#include "common/image/decode_gray.hpp"
#include "common/msg/validate.hpp"

namespace omnislam::tracker_service {

Result<cv::Mat> decode_gray(const msg::Image& image, std::string_view what) {
  if (auto s = msg::validate(image, what); !s) return s.error();
  const std::string enc = image.encoding().to_string();
  const int w = static_cast<int>(image.width()), h = static_cast<int>(image.height());
  auto* data = const_cast<std::uint8_t*>(image.data().data());
  const std::size_t step = image.step();
  if (enc == "mono8") return cv::Mat(h, w, CV_8UC1, data, step);
  if (enc == "rgb8" || enc == "bgr8") {
    cv::Mat gray;
    cv::cvtColor(cv::Mat(h, w, CV_8UC3, data, step), gray,
                 enc == "rgb8" ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
    return gray;
  }
  if (enc == "mono16") {
    // Little-endian 16-bit samples (as the CDR payload and every host here).
    cv::Mat gray;
    cv::Mat(h, w, CV_16UC1, data, step).convertTo(gray, CV_8UC1, 1.0 / 256.0);
    return gray;
  }
  if (enc == "png" || enc == "jpeg") {
    if (auto s = dataset::check_image_header(image.data(), enc); !s) return fail(fmt::format("{}: {}", what, s.message()));
    auto decoded = image::decode_gray(image.data(), enc);
    if (!decoded) return fail(fmt::format("{}: {}", what, decoded.message()));
    cv::Mat gray = std::move(*decoded);
    if (gray.cols != w || gray.rows != h)
      return fail(fmt::format("{}: decoded {} image is {}x{}, the message says {}x{}", what, enc,
                              gray.cols, gray.rows, w, h));
    return gray;
  }
  return fail(fmt::format("{}: encoding '{}' is not supported by the tracker "
                          "(mono8, rgb8, bgr8, mono16, png, jpeg)", what, enc));
}

}  // namespace omnislam::tracker_service
