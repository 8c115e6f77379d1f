#include "common/dataset/dropout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>

#include "common/core/time.hpp"

namespace omnislam::dataset {
namespace {

// Largest start/duration accepted [s]: far beyond any recording, small
// enough that the window in ns cannot overflow.
constexpr double kMaxDropoutSeconds = 1e6;
constexpr int kMaxCameraIndex = 1000;

std::optional<double> parse_seconds(const std::string& v) {
  if (v.empty()) return std::nullopt;
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (end != v.c_str() + v.size() || !std::isfinite(d)) return std::nullopt;
  return d;
}

std::optional<int> parse_index(const std::string& v) {
  if (v.empty() || v.size() > 4) return std::nullopt;
  for (char c : v)
    if (c < '0' || c > '9') return std::nullopt;
  const int i = std::atoi(v.c_str());
  if (i > kMaxCameraIndex) return std::nullopt;
  return i;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// The raw pixel format the wire decode (services/sensor_replayer/image_wire)
// gives for these file bytes, so a black image looks like a decoded one.
std::string decoded_encoding(const ImageEvent& im) {
  const auto& b = im.data;
  if (im.encoding == "png" && b.size() >= 26) {
    const std::uint8_t depth = b[24], colour = b[25];
    if (colour == 0) return depth == 16 ? "mono16" : "mono8";
    return "rgb8";
  }
  if (im.encoding == "jpeg") {
    // Components of the first frame header (SOFn): 1 = grey.
    std::size_t at = 2;
    while (at + 4 <= b.size() && b[at] == 0xFF) {
      const std::uint8_t m = b[at + 1];
      if (m == 0xFF) { ++at; continue; }
      if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) { at += 2; continue; }
      if (m == 0xD9 || m == 0xDA) break;
      const std::size_t len = std::size_t(b[at + 2]) << 8 | b[at + 3];
      if (len < 2) break;
      if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
        if (at + 10 <= b.size()) return b[at + 9] == 1 ? "mono8" : "rgb8";
        break;
      }
      at += 2 + len;
    }
  }
  return "mono8";
}

std::size_t bytes_per_pixel(const std::string& encoding) {
  if (encoding == "mono8") return 1;
  if (encoding == "mono16") return 2;
  return 3;  // rgb8, bgr8
}

class DropoutReader final : public DatasetReader {
 public:
  DropoutReader(std::unique_ptr<DatasetReader> inner, std::vector<DropoutSpec> specs, DatasetOptions options,
                std::shared_ptr<DropoutCounts> counts)
      : DatasetReader(std::move(options)), inner_(std::move(inner)), specs_(std::move(specs)),
        counts_(counts ? std::move(counts) : std::make_shared<DropoutCounts>()) {}

  Result<std::optional<Event>> next() override {
    for (;;) {
      auto e = inner_->next();
      if (!e) return e;
      if (!*e) {
        if (!end_warned_) {
          end_warned_ = true;
          for (const auto& s : specs_)
            if (!t0_ || last_ns_ < *t0_ + s_to_ns(s.start_s))
              warn("dropout " + s.to_string() + ": the data ends before the window starts (" +
                   (t0_ ? std::to_string(ns_to_s(last_ns_ - *t0_)) + " s of data" : std::string("no data")) +
                   "); nothing dropped");
        }
        return e;
      }
      Event& ev = **e;
      if (auto* c = std::get_if<CalibrationEvent>(&ev)) {
        const int n = static_cast<int>(c->rig.cameras.size());
        for (const auto& s : specs_)
          for (int i : s.cameras)
            if (i >= n)
              return fail("dropout " + s.to_string() + ": camera " + std::to_string(i) + " is not in the rig (" +
                          std::to_string(n) + " cameras, indices 0.." + std::to_string(n - 1) + ")");
        if (std::any_of(specs_.begin(), specs_.end(),
                        [](const DropoutSpec& s) { return s.sensor == DropoutSpec::Sensor::lidar; }) &&
            !c->rig.lidar)
          warn("dropout lidar: the rig has no LiDAR; nothing to drop");
        return e;
      }
      const TimeNs stamp = event_stamp(ev);
      if (!t0_) t0_ = stamp;
      last_ns_ = std::max(last_ns_, stamp);
      auto in_window = [&](const DropoutSpec& s) {
        const TimeNs from = *t0_ + s_to_ns(s.start_s);
        return stamp >= from && stamp < from + s_to_ns(s.duration_s);
      };
      bool withheld = false;
      if (auto* im = std::get_if<ImageEvent>(&ev)) {
        bool black = false;
        for (const auto& s : specs_) {
          if (s.sensor != DropoutSpec::Sensor::cameras || !s.covers_camera(im->camera_index) || !in_window(s))
            continue;
          (s.mode == DropoutSpec::Mode::silent ? withheld : black) = true;
        }
        if (withheld) ++counts_->images_withheld;
        else if (black) blacken(*im);
      } else if (std::holds_alternative<ScanEvent>(ev)) {
        for (const auto& s : specs_) withheld = withheld || (s.sensor == DropoutSpec::Sensor::lidar && in_window(s));
        if (withheld) ++counts_->scans_withheld;
      }
      if (!withheld) return e;
    }
  }

  Status rewind() override {
    t0_.reset();
    last_ns_ = 0;
    end_warned_ = false;
    return inner_->rewind();
  }

  std::string description() const override {
    std::string d = inner_->description() + " with dropouts";
    for (const auto& s : specs_) d += " [" + s.to_string() + "]";
    return d;
  }

 private:
  void blacken(ImageEvent& im) {
    ++counts_->images_blacked;
    const bool compressed = im.encoding == "png" || im.encoding == "jpeg";
    if (compressed) {
      // Only a size the header states within limits; otherwise the bytes
      // stay and the decode names the problem as it would without dropout.
      if (!check_image_header(im.data, im.encoding)) return;
      const auto size = im.encoding == "png" ? png_size(im.data) : jpeg_size(im.data);
      im.encoding = decoded_encoding(im);
      im.width = size->first;
      im.height = size->second;
      im.step = static_cast<std::uint32_t>(im.width * bytes_per_pixel(im.encoding));
      im.data.assign(static_cast<std::size_t>(im.step) * im.height, 0);
    } else {
      std::fill(im.data.begin(), im.data.end(), std::uint8_t{0});
    }
  }

  std::unique_ptr<DatasetReader> inner_;
  std::vector<DropoutSpec> specs_;
  std::shared_ptr<DropoutCounts> counts_;
  std::optional<TimeNs> t0_;
  TimeNs last_ns_ = 0;
  bool end_warned_ = false;
};

}  // namespace

bool DropoutSpec::covers_camera(int index) const {
  if (sensor != Sensor::cameras) return false;
  return cameras.empty() || std::find(cameras.begin(), cameras.end(), index) != cameras.end();
}

std::string DropoutSpec::to_string() const {
  std::ostringstream o;
  if (sensor == Sensor::lidar) {
    o << "lidar";
  } else {
    o << "cameras=";
    if (cameras.empty()) o << "all";
    for (std::size_t i = 0; i < cameras.size(); ++i) o << (i ? "+" : "") << cameras[i];
  }
  o << ",start=" << start_s << ",duration=" << duration_s;
  if (sensor == Sensor::cameras) o << ",mode=" << (mode == Mode::silent ? "silent" : "black");
  return o.str();
}

Result<DropoutSpec> parse_dropout(const std::string& text) {
  const std::string where = "dropout '" + text + "': ";
  DropoutSpec s;
  bool have_sensor = false, have_start = false, have_duration = false, have_mode = false;
  for (const std::string& part : split(text, ',')) {
    const auto eq = part.find('=');
    const std::string key = part.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : part.substr(eq + 1);
    if (key == "lidar" && eq == std::string::npos) {
      if (have_sensor) return fail(where + "name one sensor: cameras=... or lidar");
      have_sensor = true;
      s.sensor = DropoutSpec::Sensor::lidar;
    } else if (key == "cameras" || key == "camera") {
      if (have_sensor) return fail(where + "name one sensor: cameras=... or lidar");
      have_sensor = true;
      s.sensor = DropoutSpec::Sensor::cameras;
      if (value == "all") continue;
      std::vector<int> idx;
      const auto dash = value.find('-');
      if (dash != std::string::npos) {
        auto a = parse_index(value.substr(0, dash)), b = parse_index(value.substr(dash + 1));
        if (!a || !b || *a > *b)
          return fail(where + "cameras='" + value + "': a range is FIRST-LAST with 0 <= FIRST <= LAST <= " +
                      std::to_string(kMaxCameraIndex));
        for (int i = *a; i <= *b; ++i) idx.push_back(i);
      } else {
        for (const std::string& v : split(value, '+')) {
          auto i = parse_index(v);
          if (!i)
            return fail(where + "cameras='" + value + "': expected an index (3), a range (1-5), indices joined "
                        "by '+' (0+2+4) or all, each 0.." + std::to_string(kMaxCameraIndex));
          if (std::find(idx.begin(), idx.end(), *i) == idx.end()) idx.push_back(*i);
        }
      }
      s.cameras = std::move(idx);
    } else if (key == "start" || key == "duration") {
      auto d = parse_seconds(value);
      if (!d || *d < 0 || *d > kMaxDropoutSeconds || (key == "duration" && *d <= 0))
        return fail(where + key + "='" + value + "': expected seconds, " +
                    (key == "start" ? "0" : "above 0") + " to " + std::to_string(int(kMaxDropoutSeconds)));
      (key == "start" ? s.start_s : s.duration_s) = *d;
      (key == "start" ? have_start : have_duration) = true;
    } else if (key == "mode") {
      if (value == "silent") s.mode = DropoutSpec::Mode::silent;
      else if (value == "black") s.mode = DropoutSpec::Mode::black;
      else return fail(where + "mode='" + value + "': expected silent or black");
      have_mode = true;
    } else {
      return fail(where + "unknown part '" + part +
                  "' (expected cameras=SET or lidar, start=S, duration=S, mode=silent|black)");
    }
  }
  if (!have_sensor) return fail(where + "no sensor: start with cameras=SET or lidar");
  if (!have_start) return fail(where + "no start=S [s from the first stamp]");
  if (!have_duration) return fail(where + "no duration=S [s]");
  if (s.sensor == DropoutSpec::Sensor::lidar && have_mode && s.mode != DropoutSpec::Mode::silent)
    return fail(where + "the LiDAR can only be silent (mode=black is for cameras)");
  return s;
}

Result<std::vector<DropoutSpec>> parse_dropouts(const std::vector<std::string>& texts) {
  std::vector<DropoutSpec> out;
  for (const auto& t : texts) {
    auto d = parse_dropout(t);
    if (!d) return d.error();
    out.push_back(std::move(*d));
  }
  return out;
}

Result<std::unique_ptr<DatasetReader>> with_dropouts(std::unique_ptr<DatasetReader> inner,
                                                     std::vector<DropoutSpec> specs, DatasetOptions options,
                                                     std::shared_ptr<DropoutCounts> counts) {
  if (!inner) return fail("with_dropouts: no reader");
  return std::unique_ptr<DatasetReader>(
      new DropoutReader(std::move(inner), std::move(specs), std::move(options), std::move(counts)));
}

}  // namespace omnislam::dataset
