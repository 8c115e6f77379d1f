#include "common/dataset/item_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "common/core/limits.hpp"
#include "common/dataset/files.hpp"

namespace omnislam::dataset::detail {

ItemReader::ItemReader(DatasetOptions options, std::string description,
                       CalibrationEvent calibration, std::vector<Item> items, ScanLayout layout)
    : DatasetReader(std::move(options)),
      description_(std::move(description)),
      calibration_(std::move(calibration)),
      items_(std::move(items)),
      layout_(layout) {}

Status ItemReader::rewind() {
  next_ = 0;
  calibration_sent_ = false;
  return {};
}

Result<std::optional<Event>> ItemReader::next() {
  if (!calibration_sent_) {
    calibration_sent_ = true;
    return std::optional<Event>(calibration_);
  }
  while (next_ < items_.size()) {
    if (auto e = load(items_[next_++])) return std::optional<Event>(std::move(*e));
  }
  return std::optional<Event>();
}

std::optional<Event> ItemReader::load(const Item& item) {
  auto bytes = read_bytes(item.path);
  if (!bytes) {
    warn(item.path + " (listed in " + item.where + "): " +
         (bytes.message().find("cannot open") != std::string::npos ? "missing or unreadable"
                                                                      : bytes.message()) +
         "; skipped");
    return std::nullopt;
  }
  if (item.camera_index >= 0) {
    ImageEvent im;
    im.camera_index = item.camera_index;
    im.stamp_ns = item.stamp_ns;
    im.source = item.path;
    if (!identify_compressed(*bytes, &im)) {
      warn(item.path + ": not a PNG or JPEG file (" + std::to_string(bytes->size()) +
           " bytes); skipped");
      return std::nullopt;
    }
    const auto& cams = calibration_.rig.cameras;
    if (item.camera_index >= static_cast<int>(cams.size())) {
      warn(item.path + ": camera " + std::to_string(item.camera_index) +
           " is not in the calibration (" + std::to_string(cams.size()) + " cameras); skipped");
      return std::nullopt;
    }
    const auto& cam = cams[item.camera_index];
    // A size beyond the limits is not a calibration mismatch: the decode
    // guard (dataset::check_image_header) names and skips that image.
    const bool plausible = im.width <= limits::kMaxImageSide && im.height <= limits::kMaxImageSide;
    if (im.width != 0 && plausible && (static_cast<int>(im.width) != cam.camera.width() ||
                          static_cast<int>(im.height) != cam.camera.height())) {
      warn(item.path + ": image is " + std::to_string(im.width) + "x" + std::to_string(im.height) +
           " but the calibration of " + cam.name + " says " + std::to_string(cam.camera.width()) +
           "x" + std::to_string(cam.camera.height()) + "; delivered as it is");
    }
    im.data = std::move(*bytes);
    return Event(std::move(im));
  }
  ScanEvent sc;
  sc.stamp_ns = item.stamp_ns;
  sc.source = item.path;
  if (calibration_.rig.lidar) sc.sensor_name = calibration_.rig.lidar->name;
  const std::size_t rec = sizeof(float) * layout_.floats_per_point;
  const std::size_t n = bytes->size() / rec;
  if (bytes->size() % rec != 0) {
    warn(item.path + ": " + std::to_string(bytes->size()) + " bytes is not a whole number of " +
         std::to_string(rec) + "-byte points (truncated?); the " + std::to_string(n) +
         " complete points are delivered, the partial one at offset " + std::to_string(n * rec) +
         " is dropped");
  }
  if (n > limits::kMaxScanPoints) {
    warn(item.path + ": " + std::to_string(n) + " points, more than the " + std::to_string(limits::kMaxScanPoints) +
         " a scan may have (limits::kMaxScanPoints); skipped");
    return std::nullopt;
  }
  sc.xyz.resize(3 * n);
  sc.intensity.resize(n);
  if (layout_.time_field >= 0) sc.time_offset_ns.resize(n);
  std::vector<float> p(layout_.floats_per_point);
  std::size_t bad_time = 0;
  for (std::size_t k = 0; k < n; ++k) {
    std::memcpy(p.data(), bytes->data() + k * rec, rec);
    sc.xyz[3 * k] = p[0];
    sc.xyz[3 * k + 1] = p[1];
    sc.xyz[3 * k + 2] = p[2];
    sc.intensity[k] = p[3];
    if (layout_.time_field >= 0) {
      const double t = p[layout_.time_field];
      if (!std::isfinite(t) || std::abs(t) > 2.0) {
        ++bad_time;
        sc.time_offset_ns[k] = 0;
      } else {
        sc.time_offset_ns[k] = static_cast<std::int32_t>(std::llround(t * 1e9));
      }
    }
  }
  if (bad_time) {
    warn(item.path + ": " + std::to_string(bad_time) +
         " points have a time that is not finite or more than 2 s from the scan stamp; set to 0");
  }
  return Event(std::move(sc));
}

std::vector<Item> sort_items(std::vector<Item> items,
                             const std::function<void(const std::string&)>& warn) {
  // Per sensor, in list order: repeated stamps are dropped, stamps that go
  // back are reported (and then sorted).
  std::map<int, std::pair<TimeNs, std::string>> last;
  std::vector<Item> kept;
  std::map<std::pair<int, TimeNs>, std::string> seen;
  for (auto& it : items) {
    const auto key = std::make_pair(it.camera_index, it.stamp_ns);
    if (auto s = seen.find(key); s != seen.end()) {
      warn(it.where + ": duplicate timestamp " + std::to_string(it.stamp_ns) + " (also at " +
           s->second + "); this line skipped");
      continue;
    }
    seen[key] = it.where;
    auto l = last.find(it.camera_index);
    if (l != last.end() && it.stamp_ns < l->second.first) {
      warn(it.where + ": timestamp " + std::to_string(it.stamp_ns) + " is earlier than " +
           std::to_string(l->second.first) + " at " + l->second.second +
           " (not monotonic); the stream is sorted by time");
    }
    last[it.camera_index] = {it.stamp_ns, it.where};
    kept.push_back(std::move(it));
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Item& a, const Item& b) {
    if (a.stamp_ns != b.stamp_ns) return a.stamp_ns < b.stamp_ns;
    const int ka = a.camera_index < 0 ? 1 << 30 : a.camera_index;
    const int kb = b.camera_index < 0 ? 1 << 30 : b.camera_index;
    return ka < kb;
  });
  return kept;
}

}  // namespace omnislam::dataset::detail
