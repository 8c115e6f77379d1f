#include "services/tracker/tracker_node.hpp"

#include <fmt/format.h>

#include "common/msg/trace.hpp"
#include "common/transport/topics.hpp"
#include "services/tracker/feature_msg.hpp"
#include "services/tracker/image_decode.hpp"

namespace omnislam::tracker_service {

TrackerNode::TrackerNode(Options options, NodeSink sink) : options_(std::move(options)), sink_(std::move(sink)) {
  if (options_.stage.empty()) options_.stage = service_name(options_.camera);
}

void TrackerNode::add(const std::string& counter, std::uint64_t n) {
  counters_[counter] += n;
  sink_.count(counter, n);
}
void TrackerNode::set(const std::string& counter, std::uint64_t value) {
  counters_[counter] = value;
  sink_.gauge(counter, value);
}

Status TrackerNode::set_rig(const Rig& rig) {
  tracker_.reset();
  last_image_seq_.reset();
  last_frame_.reset();
  const int camera = options_.camera;
  if (camera < 0 || camera >= static_cast<int>(rig.cameras.size()))
    return fail(fmt::format("{}: camera {} is not in the rig calibration ({} cameras)", topics::kRigCalibration,
                            camera, rig.cameras.size()));
  auto t = tracking::Tracker::create(rig.cameras[camera].camera, camera, options_.tracker);
  if (!t) return t.error().context(fmt::format("camera {} ({})", camera, rig.cameras[camera].name));
  tracker_.emplace(std::move(*t));
  return {};
}

void TrackerNode::on_quota(const msg::BudgetQuota& m) {
  for (const auto& c : m.quotas())
    if (static_cast<int>(c.camera_index()) == options_.camera) quota_ = c.quota();
}

std::uint32_t TrackerNode::quota() const {
  return quota_ ? *quota_ : static_cast<std::uint32_t>(options_.tracker.default_quota);
}

std::optional<msg::FeatureSet> TrackerNode::on_image(const msg::Image& image) {
  add("frames_in");
  if (!tracker_) {
    add("frames_not_ready");
    return std::nullopt;
  }
  if (last_image_seq_ && image.image_seq() == *last_image_seq_) {
    add("duplicate_images");
    return std::nullopt;
  }
  last_image_seq_ = image.image_seq();

  const int camera = options_.camera;
  const std::string what = topics::camera_image(camera);
  const std::uint32_t use_quota = quota();
  msg::FeatureSet out;
  Status input = ok_status();
  if (static_cast<int>(image.camera_index()) != camera) {
    input = fail(fmt::format("{}: camera_index {} on the topic of camera {}", what, image.camera_index(), camera));
  } else if (auto gray = decode_gray(image, what); !gray) {
    input = gray.error();
  } else if (auto frame = tracker_->process(*gray, image.trace().exposure_ns(), use_quota); !frame) {
    input = frame.error().context(what);
  } else {
    out = to_msg(*frame, image.trace());
    set("features_published", frame->features.size());
    set("features_live", frame->num_candidates);
    set("last_total_us", static_cast<std::uint64_t>(frame->timings.total_ms * 1000));
    last_frame_ = std::move(*frame);
    if (bad_run_ > 0)
      sink_.info(fmt::format("{}: images usable again after {} bad ones in a row", what, bad_run_));
    bad_run_ = 0;
    bad_kind_.clear();
  }
  if (!input) {
    add("bad_images");
    // A run of bad images for one reason (a camera black for 5 s: 50
    // warnings) is said once, and again when the reason changes; the count
    // is in bad_images, and the end of the run is said.
    std::string kind = input.message();
    std::erase_if(kind, [](char c) { return (c >= '0' && c <= '9') || c == '.'; });
    if (kind != bad_kind_) {
      sink_.warn(bad_run_ == 0 ? input.message()
                               : input.message() + " (after " + std::to_string(bad_run_) + " bad images of another kind)");
      bad_kind_ = std::move(kind);
    }
    ++bad_run_;
    out = empty_feature_set(image.trace(), camera, tracker_->camera().width(), tracker_->camera().height(), use_quota);
  }
  msg::add_stage(out.trace(), options_.stage);
  add("frames_out");
  return out;
}

}  // namespace omnislam::tracker_service
