#include "common/msg/ros2.hpp"

namespace omnislam::ros2 {

int point_field_size(std::uint8_t datatype) {
  static const int kSize[9] = {0, 1, 1, 2, 2, 4, 4, 4, 8};
  return datatype <= 8 ? kSize[datatype] : 0;
}

Result<std::string> dds_topic(std::string_view ros_name) {
  const std::string what = "ROS 2 topic name '" + std::string(ros_name) + "'";
  if (ros_name.empty()) return fail(what + ": empty");
  std::string_view n = ros_name;
  if (n.front() == '/') n.remove_prefix(1);
  if (n.empty()) return fail(what + ": no name after '/'");
  if (n.back() == '/') return fail(what + ": ends with '/'");
  bool token_start = true;
  for (char c : n) {
    if (c == '/') {
      if (token_start) return fail(what + ": contains '//'");
      token_start = true;
      continue;
    }
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    const bool digit = c >= '0' && c <= '9';
    if (!alpha && !digit) {
      return fail(what + ": character '" + std::string(1, c) +
                  "' is not allowed (only A-Z a-z 0-9 _ /; no '~' or '{}' substitutions: "
                  "give the full name)");
    }
    if (token_start && digit) return fail(what + ": a name part starts with a digit");
    token_start = false;
  }
  return "rt/" + std::string(n);
}

Time to_time(std::int64_t stamp_ns) {
  std::int64_t sec = stamp_ns / 1'000'000'000;
  std::int64_t nsec = stamp_ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    --sec;
  }
  Time t;
  t.sec(static_cast<std::int32_t>(sec));
  t.nanosec(static_cast<std::uint32_t>(nsec));
  return t;
}

std::int64_t stamp_ns(const Time& t) {
  return static_cast<std::int64_t>(t.sec()) * 1'000'000'000 + t.nanosec();
}

Header make_header(std::int64_t ns, const std::string& frame_id) {
  Header h;
  h.stamp(to_time(ns));
  h.frame_id(frame_id);
  return h;
}

Quaternion identity_quaternion() {
  Quaternion q;
  q.w(1.0);
  return q;
}

}  // namespace omnislam::ros2
