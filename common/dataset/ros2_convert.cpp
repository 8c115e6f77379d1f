#include "common/dataset/ros2_convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace omnislam::dataset {

Result<ImageEvent> image_event(const ros2::Image& m, const std::string& where) {
  ImageEvent e;
  e.stamp_ns = ros2::stamp_ns(m.header().stamp());
  e.height = m.height();
  e.width = m.width();
  e.encoding = m.encoding();
  e.step = m.step();
  if (e.encoding == "8UC1") e.encoding = "mono8";
  if (e.encoding == "8UC3") e.encoding = "bgr8";
  if (e.encoding != "mono8" && e.encoding != "rgb8" && e.encoding != "bgr8" && e.encoding != "mono16")
    return fail(where + ": image encoding '" + e.encoding + "' is not supported");
  if (e.encoding == "mono16" && m.is_bigendian())
    return fail(where + ": big-endian mono16 images are not supported");
  if (static_cast<std::uint64_t>(e.step) * e.height != m.data().size()) {
    return fail(where + ": step " + std::to_string(e.step) + " x height " + std::to_string(e.height) +
                " != " + std::to_string(m.data().size()) + " data bytes");
  }
  e.data = m.data();
  e.source = where;
  return e;
}

Result<ImageEvent> image_event(const ros2::CompressedImage& m, const std::string& where) {
  ImageEvent e;
  e.stamp_ns = ros2::stamp_ns(m.header().stamp());
  if (!identify_compressed(m.data(), &e))
    return fail(where + ": compressed image format '" + m.format() + "' is not png or jpeg");
  e.data = m.data();
  e.source = where;
  return e;
}

namespace {
// double -> float without undefined behaviour: finite values beyond float's
// range become +-FLT_MAX (NaN and infinities pass as they are).
float to_float(double v) {
  constexpr double hi = std::numeric_limits<float>::max();
  return std::isfinite(v) ? static_cast<float>(std::min(hi, std::max(-hi, v))) : static_cast<float>(v);
}
std::int32_t clamp_i32(double v) {
  if (!std::isfinite(v)) return 0;
  constexpr double lo = std::numeric_limits<std::int32_t>::min(), hi = std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(std::llround(std::min(hi, std::max(lo, v))));
}
}  // namespace

Result<ScanEvent> scan_event(const ros2::PointCloud2& m, const std::string& where) {
  ScanEvent s;
  s.stamp_ns = ros2::stamp_ns(m.header().stamp());
  if (m.is_bigendian()) return fail(where + ": big-endian point data is not supported");
  const std::uint64_t height = m.height(), width = m.width(), step = m.point_step();
  // One row: row_step does not matter (some drivers leave it 0).
  const std::uint64_t row_step = height <= 1 ? width * step : m.row_step();
  const auto& data = m.data();
  const std::uint64_t n = height * width;
  // Each product of two uint32 fits in 64 bits; checked in this order no sum overflows.
  const bool fits = n == 0 || (step > 0 && width * step <= row_step &&
                               (height - 1) * row_step <= data.size() &&
                               (height - 1) * row_step + width * step <= data.size());
  if (!fits) {
    return fail(where + ": " + std::to_string(height) + " x " + std::to_string(width) + " points of " +
                std::to_string(step) + " bytes (rows of " + std::to_string(row_step) + ") do not fit in " +
                std::to_string(data.size()) + " data bytes");
  }
  auto find = [&](std::initializer_list<const char*> names) -> const ros2::PointField* {
    for (const char* nm : names)
      for (const auto& f : m.fields()) {
        const int size = ros2::point_field_size(f.datatype());
        if (f.name() == nm && size > 0 && static_cast<std::uint64_t>(f.offset()) + size <= step) return &f;
      }
    return nullptr;
  };
  auto value = [&](const ros2::PointField& f, std::uint64_t k) -> double {
    const std::uint8_t* p = data.data() + (k / width) * row_step + (k % width) * step + f.offset();
    switch (static_cast<ros2::PointFieldType>(f.datatype())) {
      case ros2::PointFieldType::INT8: return static_cast<std::int8_t>(*p);
      case ros2::PointFieldType::UINT8: return *p;
      case ros2::PointFieldType::INT16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
      case ros2::PointFieldType::UINT16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
      case ros2::PointFieldType::INT32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
      case ros2::PointFieldType::UINT32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
      case ros2::PointFieldType::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
      default: { double v; std::memcpy(&v, p, 8); return v; }
    }
  };
  const auto *x = find({"x"}), *y = find({"y"}), *z = find({"z"});
  if (!x || !y || !z) return fail(where + ": PointCloud2 without x, y, z fields (within point_step)");
  const auto* in = find({"intensity", "reflectivity"});
  const auto* ring = find({"ring"});
  const auto* t_rel_s = find({"time"});       // float seconds since the sweep start (Velodyne)
  const auto* t_rel_ns = find({"t"});         // uint32 ns since the sweep start (Ouster)
  const auto* t_abs_s = find({"timestamp"});  // float64 absolute seconds (Hesai, Livox)
  s.xyz.resize(3 * n);
  if (in) s.intensity.resize(n);
  if (ring) s.ring.resize(n);
  if (t_rel_s || t_rel_ns || t_abs_s) s.time_offset_ns.resize(n);
  for (std::uint64_t k = 0; k < n; ++k) {
    s.xyz[3 * k] = to_float(value(*x, k));
    s.xyz[3 * k + 1] = to_float(value(*y, k));
    s.xyz[3 * k + 2] = to_float(value(*z, k));
    if (in) s.intensity[k] = to_float(value(*in, k));
    if (ring) s.ring[k] = static_cast<std::uint16_t>(std::min(65535.0, std::max(0.0, value(*ring, k))));
    if (t_rel_s) s.time_offset_ns[k] = clamp_i32(value(*t_rel_s, k) * 1e9);
    else if (t_rel_ns) s.time_offset_ns[k] = clamp_i32(value(*t_rel_ns, k));
    else if (t_abs_s) s.time_offset_ns[k] = clamp_i32(value(*t_abs_s, k) * 1e9 - static_cast<double>(s.stamp_ns));
  }
  s.source = where;
  return s;
}

}  // namespace omnislam::dataset
