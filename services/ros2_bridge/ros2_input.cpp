#include "services/ros2_bridge/ros2_input.hpp"

#include "common/dataset/ros2_convert.hpp"
#include "common/msg/trace.hpp"

namespace omnislam::ros2bridge {

Result<msg::Image> Ros2Input::finish(Result<dataset::ImageEvent> e, int camera, const std::string& topic) {
  if (!e) return e.error();
  if (camera < 0 || camera >= static_cast<int>(rig_.cameras.size()))
    return fail(topic + ": camera index " + std::to_string(camera) + " is not in the rig (" +
                std::to_string(rig_.cameras.size()) + " cameras)");
  const auto& cam = rig_.cameras[camera];
  if (e->encoding == "jpeg") {
    if (auto sz = dataset::jpeg_size(e->data)) {
      e->width = sz->first;
      e->height = sz->second;
    }
  }
  if (e->width != 0 && (static_cast<int>(e->width) != cam.camera.width() ||
                        static_cast<int>(e->height) != cam.camera.height())) {
    return fail(topic + ": image is " + std::to_string(e->width) + "x" + std::to_string(e->height) +
                " but camera " + std::to_string(camera) + " '" + cam.name + "' of the rig is " +
                std::to_string(cam.camera.width()) + "x" + std::to_string(cam.camera.height()));
  }
  e->camera_index = camera;
  msg::Image m = dataset::to_msg(*e, frames_.on_image(e->stamp_ns), image_seq_[camera]++, cam.name);
  msg::add_stage(m.trace(), "ros2_input");
  return m;
}

Result<msg::Image> Ros2Input::image(const ros2::Image& m, int camera, const std::string& topic) {
  return finish(dataset::image_event(m, topic), camera, topic);
}

Result<msg::Image> Ros2Input::image(const ros2::CompressedImage& m, int camera, const std::string& topic) {
  return finish(dataset::image_event(m, topic), camera, topic);
}

Result<msg::PointCloud> Ros2Input::scan(const ros2::PointCloud2& m, const std::string& topic) {
  auto s = dataset::scan_event(m, topic);
  if (!s) return s.error();
  if (rig_.lidar) s->sensor_name = rig_.lidar->name;
  msg::PointCloud pc = dataset::to_msg(*s, frames_.current(), scan_seq_++);
  msg::add_stage(pc.trace(), "ros2_input");
  return pc;
}

}  // namespace omnislam::ros2bridge
