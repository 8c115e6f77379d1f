// Our MCAP files read by an independent implementation: Foxglove's @mcap/core
// (records, CRCs, summary, indexes) and @foxglove/omgidl-serialization
// (decodes our CDR with the IDL text we embed), through validator/validate.js.
// Every contract type, fully populated (the dds-probe fixtures), with each
// chunk compression; the expected field values come from the C++ messages.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/dataset/contract_mcap.hpp"
#include "common/transport/topics.hpp"
#include "tests/mcap/validator_run.hpp"
#include "tools/dds-probe/samples.hpp"

using namespace omnislam;
using nlohmann::json;

namespace {

const std::string kNode = OMNISLAM_NODE;
const std::string kValidator = OMNISLAM_MCAP_VALIDATOR;

template <class V>
std::string I(V v) {
  return std::to_string(v);
}

void trace_fields(json& f, const msg::Trace& t) {
  f["trace.exposure_ns"] = I(t.exposure_ns());
  f["trace.frame_seq"] = I(t.frame_seq());
  f["trace.stages.length"] = I(t.stages().size());
  if (t.stages().size() > 1) {
    f["trace.stages[1].stage"] = t.stages()[1].stage().to_string();
    f["trace.stages[1].stamp_ns"] = I(t.stages()[1].stamp_ns());
  }
}

json fields(const msg::Image& m) {
  json f;
  trace_fields(f, m.trace());
  f["camera_index"] = I(m.camera_index());
  f["camera_name"] = m.camera_name().to_string();
  f["image_seq"] = I(m.image_seq());
  f["width"] = I(m.width());
  f["height"] = I(m.height());
  f["encoding"] = m.encoding().to_string();
  f["step"] = I(m.step());
  f["data.length"] = I(m.data().size());
  f["data[0]"] = I(m.data().front());
  f["data[" + I(m.data().size() - 1) + "]"] = I(m.data().back());
  return f;
}
json fields(const msg::RigCalibration& m) {
  json f;
  f["stamp_ns"] = I(m.stamp_ns());
  f["rig_name"] = m.rig_name().to_string();
  f["cameras.length"] = I(m.cameras().size());
  f["cameras[1].name"] = m.cameras()[1].name().to_string();
  f["cameras[1].model"] = m.cameras()[1].model().to_string();
  f["cameras[1].params[2]"] = m.cameras()[1].params()[2];
  f["cameras[1].width"] = I(m.cameras()[1].width());
  f["cameras[0].T_rig_cam.translation.y"] = m.cameras()[0].T_rig_cam().translation().y();
  f["cameras[0].T_rig_cam.rotation.w"] = m.cameras()[0].T_rig_cam().rotation().w();
  f["cameras[1].valid_circle_radius"] = m.cameras()[1].valid_circle_radius();
  f["has_lidar"] = m.has_lidar();
  f["lidar.name"] = m.lidar().name().to_string();
  f["lidar.T_rig_lidar.translation.z"] = m.lidar().T_rig_lidar().translation().z();
  f["lidar.scan_rate_hz"] = m.lidar().scan_rate_hz();
  return f;
}
json fields(const msg::PointCloud& m) {
  json f;
  trace_fields(f, m.trace());
  f["sensor_name"] = m.sensor_name().to_string();
  f["scan_seq"] = I(m.scan_seq());
  f["num_points"] = I(m.num_points());
  f["xyz.length"] = I(m.xyz().size());
  f["xyz[4]"] = m.xyz()[4];
  f["intensity[1]"] = m.intensity()[1];
  f["ring[2]"] = I(m.ring()[2]);
  f["time_offset_ns[3]"] = I(m.time_offset_ns()[3]);
  return f;
}
json fields(const msg::FeatureSet& m) {
  json f;
  trace_fields(f, m.trace());
  f["camera_index"] = I(m.camera_index());
  f["quota"] = I(m.quota());
  f["features.length"] = I(m.features().size());
  f["features[1].id"] = I(m.features()[1].id());
  f["features[1].u"] = m.features()[1].u();
  f["features[1].bearing_cam[2]"] = m.features()[1].bearing_cam()[2];
  f["features[1].age"] = I(m.features()[1].age());
  f["features[0].descriptor[5]"] = I(m.features()[0].descriptor()[5]);
  return f;
}
json fields(const msg::DepthSet& m) {
  json f;
  trace_fields(f, m.trace());
  f["scan_stamp_ns"] = I(m.scan_stamp_ns());
  f["depths.length"] = I(m.depths().size());
  f["depths[1].feature_id"] = I(m.depths()[1].feature_id());
  f["depths[1].range_m"] = m.depths()[1].range_m();
  f["depths[1].status"] = I(static_cast<int>(m.depths()[1].status()));
  f["depths[1].support"] = I(m.depths()[1].support());
  return f;
}
json fields(const msg::BudgetQuota& m) {
  json f;
  trace_fields(f, m.trace());
  f["total_budget"] = I(m.total_budget());
  f["quotas.length"] = I(m.quotas().size());
  f["quotas[1].weight"] = m.quotas()[1].weight();
  f["quotas[1].quota"] = I(m.quotas()[1].quota());
  return f;
}
json fields(const msg::SelectedFeatures& m) {
  json f;
  trace_fields(f, m.trace());
  f["num_cameras_in_frame"] = I(m.num_cameras_in_frame());
  f["observations.length"] = I(m.observations().size());
  f["observations[1].feature_id"] = I(m.observations()[1].feature_id());
  f["observations[1].range_m"] = m.observations()[1].range_m();
  f["observations[1].depth_status"] = I(static_cast<int>(m.observations()[1].depth_status()));
  return f;
}
json fields(const msg::TrackingFeedback& m) {
  json f;
  trace_fields(f, m.trace());
  f["inlier_ids.length"] = I(m.inlier_ids().size());
  f["inlier_ids[1]"] = I(m.inlier_ids()[1]);
  f["outlier_ids.length"] = I(m.outlier_ids().size());
  f["cameras[0].rms_residual_rad"] = m.cameras()[0].rms_residual_rad();
  return f;
}
json fields(const msg::RigPose& m) {
  json f;
  trace_fields(f, m.trace());
  f["T_world_rig.translation.x"] = m.T_world_rig().translation().x();
  f["T_world_rig.rotation.y"] = m.T_world_rig().rotation().y();
  f["covariance[7]"] = m.covariance()[7];
  f["covariance[35]"] = m.covariance()[35];
  f["state"] = I(static_cast<int>(m.state()));
  f["num_inliers"] = I(m.num_inliers());
  f["is_keyframe"] = m.is_keyframe();
  f["map_version"] = I(m.map_version());
  return f;
}
json fields(const msg::Keyframe& m) {
  json f;
  trace_fields(f, m.trace());
  f["keyframe_id"] = I(m.keyframe_id());
  f["observations.length"] = I(m.observations().size());
  f["observations[1].map_point_id"] = I(m.observations()[1].map_point_id());
  f["observations[1].bearing_cam[0]"] = m.observations()[1].bearing_cam()[0];
  return f;
}
json fields(const msg::MapPoints& m) {
  json f;
  f["stamp_ns"] = I(m.stamp_ns());
  f["map_version"] = I(m.map_version());
  f["full_snapshot"] = m.full_snapshot();
  f["points.length"] = I(m.points().size());
  f["points[1].id"] = I(m.points()[1].id());
  f["points[1].p_world.z"] = m.points()[1].p_world().z();
  f["points[1].from_lidar"] = m.points()[1].from_lidar();
  f["removed_ids[1]"] = I(m.removed_ids()[1]);
  return f;
}
json fields(const msg::Health& m) {
  json f;
  f["stamp_ns"] = I(m.stamp_ns());
  f["service"] = m.service().to_string();
  f["host"] = m.host().to_string();
  f["pid"] = I(m.pid());
  f["state"] = I(static_cast<int>(m.state()));
  f["counters.length"] = I(m.counters().size());
  f["counters[2].name"] = m.counters()[2].name().to_string();
  f["counters[2].value"] = I(m.counters()[2].value());
  f["last_error"] = m.last_error().to_string();
  return f;
}
json fields(const msg::FrameAck& m) {
  json f;
  f["service"] = m.service().to_string();
  f["exposure_ns"] = I(m.exposure_ns());
  f["frame_seq"] = I(m.frame_seq());
  f["stamp_ns"] = I(m.stamp_ns());
  return f;
}

constexpr int kPerType = 3;

template <class T>
void add_type(dataset::ContractMcapWriter& w, json& expected, std::uint64_t& log_time) {
  const std::string name = std::string(msg::type_name_v<T>).substr(15);
  const std::string topic = "omnislam/test/" + name;
  json& t = expected["topics"][topic];
  t["schema"] = msg::type_name_v<T>;
  t["count"] = kPerType;
  for (int k = 0; k < kPerType; ++k) {
    const T m = fixtures::make_sample<T>(k, 20);
    ASSERT_TRUE(w.write(topic, m, log_time += 1000).ok());
    t["messages"].push_back(fields(m));
  }
}

template <class Tuple, std::size_t... I>
void add_all(dataset::ContractMcapWriter& w, json& expected, std::uint64_t& log_time,
             std::index_sequence<I...>) {
  (add_type<std::tuple_element_t<I, Tuple>>(w, expected, log_time), ...);
}

std::string write_every_type(const std::string& name, mcap::Compression c, json& expected) {
  const std::string path = (std::filesystem::path(::testing::TempDir()) / name).string();
  mcap::WriterOptions o;
  o.compression = c;
  o.chunk_size = 16 * 1024;  // several chunks
  auto w = dataset::ContractMcapWriter::open(path, o);
  EXPECT_TRUE(w.ok()) << w.message();
  std::uint64_t t = 1'700'000'000'000'000'000ull;
  add_all<msg::TopicTypes>(**w, expected, t,
                           std::make_index_sequence<std::tuple_size_v<msg::TopicTypes>>{});
  // A full-size topic name and a 1 MB image (chunks larger than chunk_size).
  const msg::Image big = fixtures::make_sample<msg::Image>(7, 1 << 20);
  EXPECT_TRUE((*w)->write(topics::camera_image(0), big, t + 5000).ok());
  expected["topics"][topics::camera_image(0)]["count"] = 1;
  expected["topics"][topics::camera_image(0)]["messages"].push_back(fields(big));
  EXPECT_TRUE((*w)->close().ok());
  expected["message_count"] = kPerType * std::tuple_size_v<msg::TopicTypes> + 1;
  expected["compression"] = mcap::to_string(c);
  return path;
}

}  // namespace

class NpmValidator : public ::testing::TestWithParam<mcap::Compression> {};

TEST_P(NpmValidator, ReadsEveryRecordAndDecodesEveryContractType) {
  json expected;
  const std::string path =
      write_every_type(std::string("npm_") + mcap::to_string(GetParam()) + ".mcap", GetParam(), expected);
  const auto r = omnislam::testing::run_validator(kNode, kValidator, path, expected);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("validator: OK"), std::string::npos) << r.output;
}

INSTANTIATE_TEST_SUITE_P(Compressions, NpmValidator,
                         ::testing::Values(mcap::Compression::None, mcap::Compression::Zstd,
                                           mcap::Compression::Lz4),
                         [](const auto& info) { return std::string(mcap::to_string(info.param)); });

TEST(NpmValidatorControl, AWrongValueOrCountMakesItFail) {
  json expected;
  const std::string path = write_every_type("npm_control.mcap", mcap::Compression::Zstd, expected);
  json wrong = expected;
  wrong["topics"]["omnislam/test/RigPose"]["messages"][1]["map_version"] = "123456789";
  auto r = omnislam::testing::run_validator(kNode, kValidator, path, wrong);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("FAIL: omnislam/test/RigPose: message 1: map_version"), std::string::npos)
      << r.output;
  wrong = expected;
  wrong["topics"]["omnislam/test/Image"]["count"] = 4;
  r = omnislam::testing::run_validator(kNode, kValidator, path, wrong);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  // A file cut short is not accepted.
  {
    std::ifstream in(path, std::ios::binary);
    std::vector<char> b((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(path + ".cut.mcap", std::ios::binary).write(b.data(), b.size() - 100);
  }
  r = omnislam::testing::run_validator(kNode, kValidator, path + ".cut.mcap", expected);
  EXPECT_NE(r.exit_code, 0) << r.output;
}
