#include "services/sensor_replayer/image_wire.hpp"

#include <cstring>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/core/limits.hpp"

namespace omnislam::replay {

Status encode_for_wire(dataset::ImageEvent& im, const std::string& encoding) {
  const bool compressed = im.encoding == "png" || im.encoding == "jpeg";
  if (encoding == "raw" && compressed) {
    // The header first (a 60000x60000 claim made OpenCV throw in a read-ahead
    // worker: the process aborted), then no exception out of the decode.
    if (auto s = dataset::check_image_header(im.data, im.encoding); !s) return fail(s.message() + "; skipped");
    cv::Mat m;
    try {
      m = cv::imdecode(im.data, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
      return fail("cannot decode the " + im.encoding + " image (" + e.err + "); skipped");
    }
    if (m.empty()) return fail("cannot decode the " + im.encoding + " image; skipped");
    try {
      if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
      if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2RGB);
    } catch (const cv::Exception& e) {
      return fail("cannot convert the decoded " + im.encoding + " image (" + e.err + "); skipped");
    }
    if (m.depth() == CV_8U) {
      im.encoding = m.channels() == 1 ? "mono8" : "rgb8";
    } else if (m.depth() == CV_16U && m.channels() == 1) {
      im.encoding = "mono16";
    } else {
      return fail("unsupported pixel format (OpenCV type " + std::to_string(m.type()) + "); skipped");
    }
    im.width = static_cast<std::uint32_t>(m.cols);
    im.height = static_cast<std::uint32_t>(m.rows);
    im.step = static_cast<std::uint32_t>(m.cols * m.elemSize());
    im.data.resize(static_cast<std::size_t>(im.step) * im.height);
    for (int r = 0; r < m.rows; ++r) std::memcpy(im.data.data() + r * im.step, m.ptr(r), im.step);
  } else if (encoding == "png" && !compressed) {
    const int type = im.encoding == "mono8" ? CV_8UC1 : im.encoding == "mono16" ? CV_16UC1 : CV_8UC3;
    const std::uint64_t row = static_cast<std::uint64_t>(im.width) * CV_ELEM_SIZE(type);
    // The pixels are wrapped, not copied: a size the bytes do not hold would be read past their end.
    if (im.width == 0 || im.height == 0 || im.width > limits::kMaxImageSide || im.height > limits::kMaxImageSide ||
        im.step < row || static_cast<std::uint64_t>(im.step) * im.height > im.data.size()) {
      return fail(im.encoding + " image of " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                  " px, step " + std::to_string(im.step) + ", " + std::to_string(im.data.size()) +
                  " bytes: the sizes do not fit the data; skipped");
    }
    std::vector<std::uint8_t> png;
    try {
      cv::Mat m(static_cast<int>(im.height), static_cast<int>(im.width), type, im.data.data(), im.step);
      cv::Mat bgr = m;
      if (im.encoding == "rgb8") cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
      if (!cv::imencode(".png", bgr, png)) return fail("cannot encode as PNG; skipped");
    } catch (const cv::Exception& e) {
      return fail("cannot encode as PNG (" + e.err + "); skipped");
    }
    im.data = std::move(png);
    im.encoding = "png";
    im.step = 0;
  }
  return {};
}

dataset::PrefetchOptions wire_prefetch_options(const std::string& encoding, int max_events, int workers) {
  dataset::PrefetchOptions o;
  o.max_events = max_events;
  o.workers = workers;
  o.prepare = [encoding](dataset::Event& e) -> Status {
    if (auto* im = std::get_if<dataset::ImageEvent>(&e)) return encode_for_wire(*im, encoding);
    return {};
  };
  return o;
}

}  // namespace omnislam::replay
