// Unit tests of the live view's DDS-free parts (services/live_bridge): the
// foxglove.websocket.v1 framing against the bytes the protocol spec defines
// (docs/spec.md of foxglove/ws-protocol), the client-message parser, base64
// against RFC 4648's test vectors, the conversions to Foxglove's schemas
// (values read back from the JSON, the point cloud's bytes decoded here
// independently), the thumbnails decoded by OpenCV's JPEG decoder, and the
// per-client send queue's drop policy (against the plain drop-oldest queue
// it replaced, on the same lagging client).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <map>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/msg/cdr.hpp"
#include "common/msg/rig_calibration.hpp"

#include "services/live_bridge/foxglove_convert.hpp"
#include "services/live_bridge/foxglove_protocol.hpp"
#include "services/live_bridge/live_converter.hpp"
#include "services/live_bridge/send_queue.hpp"
#include "services/live_bridge/thumbnail.hpp"

namespace omnislam::live {
namespace {

using nlohmann::json;

TEST(FoxgloveProtocol, MessageDataFrameIsOpcodeSubscriptionIdLogTimeLittleEndianThenPayload) {
  const std::string f = message_data_frame(0x04030201u, 0x0807060504030201ull, "xyz");
  const unsigned char expected[] = {0x01, 0x01, 0x02, 0x03, 0x04, 0x01, 0x02, 0x03, 0x04,
                                    0x05, 0x06, 0x07, 0x08, 'x',  'y',  'z'};
  ASSERT_EQ(f.size(), sizeof expected);
  EXPECT_EQ(std::memcmp(f.data(), expected, sizeof expected), 0);
  EXPECT_EQ(message_data_header(7, 0), std::string("\x01\x07\0\0\0\0\0\0\0\0\0\0\0", 13));
  EXPECT_EQ(kMessageDataHeaderSize, 13u);
}

TEST(FoxgloveProtocol, ServerInfoAndAdvertiseCarryTheSpecsFieldNames) {
  const json info = json::parse(server_info_json("omnislam", "42"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "omnislam");
  EXPECT_TRUE(info["capabilities"].is_array());
  EXPECT_EQ(info["sessionId"], "42");

  const Channel ch[2] = {{3, "omnislam/rig/pose", "cdr", "omnislam::msg::RigPose", "module m {};", "omgidl"},
                         {4, "live/pose", "json", "foxglove.PoseInFrame", "{}", "jsonschema"}};
  const json adv = json::parse(advertise_json(ch));
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 2u);
  const json& c = adv["channels"][0];
  EXPECT_EQ(c["id"], 3);
  EXPECT_EQ(c["topic"], "omnislam/rig/pose");
  EXPECT_EQ(c["encoding"], "cdr");
  EXPECT_EQ(c["schemaName"], "omnislam::msg::RigPose");
  EXPECT_EQ(c["schema"], "module m {};");
  EXPECT_EQ(c["schemaEncoding"], "omgidl");
  EXPECT_EQ(adv["channels"][1]["schemaEncoding"], "jsonschema");

  const std::uint32_t ids[] = {1, 2};
  EXPECT_EQ(json::parse(unadvertise_json(ids)), json::parse(R"({"op":"unadvertise","channelIds":[1,2]})"));
  EXPECT_EQ(json::parse(status_json(1, "slow")), json::parse(R"({"op":"status","level":1,"message":"slow"})"));
}

TEST(FoxgloveProtocol, ParsesTheSpecsSubscribeAndUnsubscribeExamples) {
  auto s = parse_client_message(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]})");
  ASSERT_TRUE(s.ok()) << s.message();
  const auto& sub = std::get<Subscribe>(*s);
  ASSERT_EQ(sub.subscriptions.size(), 2u);
  EXPECT_EQ(sub.subscriptions[0], (std::pair<std::uint32_t, std::uint32_t>{0, 3}));
  EXPECT_EQ(sub.subscriptions[1], (std::pair<std::uint32_t, std::uint32_t>{1, 5}));

  auto u = parse_client_message(R"({"op":"unsubscribe","subscriptionIds":[0,1]})");
  ASSERT_TRUE(u.ok()) << u.message();
  EXPECT_EQ(std::get<Unsubscribe>(*u).subscription_ids, (std::vector<std::uint32_t>{0, 1}));

  auto other = parse_client_message(R"({"op":"advertise","channels":[]})");
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(std::get<UnsupportedOp>(*other).op, "advertise");
}

TEST(FoxgloveProtocol, MalformedClientMessagesGetAnErrorNamingTheProblem) {
  struct Case {
    const char* text;
    const char* says;
  } cases[] = {
      {"not json", "not JSON"},
      {"[1,2]", "not a JSON object"},
      {R"({"subscriptions":[]})", "no string \"op\""},
      {R"({"op":"subscribe"})", "\"subscriptions\" must be an array"},
      {R"({"op":"subscribe","subscriptions":[{"id":1}]})", "missing \"channelId\""},
      {R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":2}]})", "\"id\" must be an integer"},
      {R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":2}]})", "\"id\" must be an integer"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":4294967296}]})", "\"channelId\" must be an integer"},
      {R"({"op":"unsubscribe","subscriptionIds":["a"]})", "subscriptionIds[0] must be an integer"},
  };
  for (const auto& c : cases) {
    auto r = parse_client_message(c.text);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.message().find(c.says), std::string::npos) << c.text << " -> " << r.message();
  }
}

TEST(FoxgloveConvert, Base64MatchesRfc4648TestVectors) {
  const std::pair<const char*, const char*> v[] = {{"", ""},         {"f", "Zg=="},     {"fo", "Zm8="},
                                                   {"foo", "Zm9v"},  {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="},
                                                   {"foobar", "Zm9vYmFy"}};
  for (const auto& [in, out] : v) {
    const std::string s(in);
    EXPECT_EQ(base64(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())), out) << in;
  }
  const std::uint8_t all[3] = {0xFF, 0xFE, 0x00};
  EXPECT_EQ(base64(all), "//4A");
}

msg::RigPose pose(std::int64_t exposure_ns, double x, double y, msg::TrackingState state = msg::TRACKING_METRIC) {
  msg::RigPose p;
  p.trace().exposure_ns(exposure_ns);
  p.T_world_rig().translation().x(x);
  p.T_world_rig().translation().y(y);
  p.T_world_rig().translation().z(0.1 / 3);
  // a rotation about z by 0.3 rad (Hamilton, scalar last)
  p.T_world_rig().rotation().z(std::sin(0.15));
  p.T_world_rig().rotation().w(std::cos(0.15));
  p.state(state);
  return p;
}

TEST(FoxgloveConvert, PoseInFrameCarriesTheExactValuesAndTheExposureAsSecNsec) {
  const msg::RigPose p = pose(1700000000123456789, 1.0 / 3, -2e-17);
  const json j = json::parse(pose_in_frame(p, "world"));
  EXPECT_EQ(j["timestamp"]["sec"], 1700000000);
  EXPECT_EQ(j["timestamp"]["nsec"], 123456789);
  EXPECT_EQ(j["frame_id"], "world");
  EXPECT_EQ(j["pose"]["position"]["x"].get<double>(), 1.0 / 3);  // bit for bit through the JSON text
  EXPECT_EQ(j["pose"]["position"]["y"].get<double>(), -2e-17);
  EXPECT_EQ(j["pose"]["position"]["z"].get<double>(), 0.1 / 3);
  EXPECT_EQ(j["pose"]["orientation"]["z"].get<double>(), std::sin(0.15));
  EXPECT_EQ(j["pose"]["orientation"]["w"].get<double>(), std::cos(0.15));
  EXPECT_EQ(j["pose"]["orientation"]["x"].get<double>(), 0.0);
  EXPECT_EQ(j.size(), 3u);  // timestamp, frame_id, pose: nothing Foxglove's schema lacks

  const json tf = json::parse(frame_transform(5, "world", "rig", p.T_world_rig()));
  EXPECT_EQ(tf["parent_frame_id"], "world");
  EXPECT_EQ(tf["child_frame_id"], "rig");
  EXPECT_EQ(tf["translation"]["x"].get<double>(), 1.0 / 3);
  EXPECT_EQ(tf["rotation"]["w"].get<double>(), std::cos(0.15));
  EXPECT_EQ(tf["timestamp"]["nsec"], 5);
}

TEST(FoxgloveConvert, TrajectorySkipsUnusablePosesAndStaysBoundedKeepingTheNewest) {
  Trajectory t(8);
  t.add(pose(1, 0, 0, msg::TRACKING_INITIALISING));
  t.add(pose(2, 0, 0, msg::TRACKING_LOST));
  EXPECT_EQ(t.size(), 0u);
  for (int i = 0; i < 100; ++i) t.add(pose(10 + i, i, 2 * i));
  EXPECT_LE(t.size(), 8u);
  EXPECT_GE(t.size(), 4u);
  const json j = json::parse(t.poses_in_frame("world"));
  EXPECT_EQ(j["poses"].size(), t.size());
  EXPECT_EQ(j["poses"].back()["position"]["x"].get<double>(), 99.0);
  EXPECT_EQ(j["poses"].back()["position"]["y"].get<double>(), 198.0);
  EXPECT_EQ(j["poses"][0]["position"]["x"].get<double>(), 0.0);  // the start stays
  EXPECT_EQ(j["timestamp"]["nsec"], 109);
  // in order along the path
  for (std::size_t i = 1; i < j["poses"].size(); ++i)
    EXPECT_GT(j["poses"][i]["position"]["x"].get<double>(), j["poses"][i - 1]["position"]["x"].get<double>());
}

// Independent of the bridge's encoder: RFC 4648 decoding written out here.
std::vector<std::uint8_t> unbase64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::vector<std::uint8_t> out;
  int bits = 0, acc = 0;
  for (char c : s) {
    const int v = val(c);
    if (v < 0) break;
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

msg::MapPoint map_point(std::uint64_t id, double x, double y, double z, bool lidar) {
  msg::MapPoint p;
  p.id(id);
  p.p_world().x(x);
  p.p_world().y(y);
  p.p_world().z(z);
  p.from_lidar(lidar);
  return p;
}

TEST(FoxgloveConvert, MapCloudFollowsSnapshotsAndDeltasAndPacksFloat32Points) {
  MapCloud map;
  msg::MapPoints snap;
  snap.full_snapshot(true);
  snap.map_version(1);
  snap.stamp_ns(2'000'000'001);
  snap.points({map_point(1, 1, 2, 3, true), map_point(2, -1, 0.5, 0, false), map_point(3, 9, 9, 9, true)});
  map.apply(snap);
  msg::MapPoints delta;
  delta.map_version(2);
  delta.stamp_ns(3'000'000'000);
  delta.points({map_point(2, -1.25, 0.5, 4, false), map_point(4, 0, 0, -7, true)});
  delta.removed_ids({3});
  map.apply(delta);
  ASSERT_EQ(map.size(), 3u);

  const json j = json::parse(map.point_cloud("world"));
  EXPECT_EQ(j["frame_id"], "world");
  EXPECT_EQ(j["point_stride"], 16);
  EXPECT_EQ(j["timestamp"]["sec"], 3);
  ASSERT_EQ(j["fields"].size(), 4u);
  const char* names[] = {"x", "y", "z", "from_lidar"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(j["fields"][i]["name"], names[i]);
    EXPECT_EQ(j["fields"][i]["offset"], 4 * i);
    EXPECT_EQ(j["fields"][i]["type"], 7);  // FLOAT32
  }
  EXPECT_EQ(j["pose"]["orientation"]["w"].get<double>(), 1.0);
  const auto bytes = unbase64(j["data"].get<std::string>());
  ASSERT_EQ(bytes.size(), 3u * 16);
  auto f = [&](int point, int field) {
    float v;
    std::memcpy(&v, bytes.data() + point * 16 + field * 4, 4);
    return v;
  };
  // ids in order 1, 2, 4: point 2 updated, point 3 removed, point 4 added
  EXPECT_EQ(f(0, 0), 1.0f);
  EXPECT_EQ(f(0, 2), 3.0f);
  EXPECT_EQ(f(0, 3), 1.0f);
  EXPECT_EQ(f(1, 0), -1.25f);
  EXPECT_EQ(f(1, 2), 4.0f);
  EXPECT_EQ(f(1, 3), 0.0f);
  EXPECT_EQ(f(2, 2), -7.0f);
  EXPECT_EQ(f(2, 3), 1.0f);

  msg::MapPoints reset;
  reset.full_snapshot(true);
  reset.points({map_point(9, 0, 0, 0, false)});
  map.apply(reset);
  EXPECT_EQ(map.size(), 1u);
}

TEST(FoxgloveConvert, ImageAnnotationsPlaceOneCamerasFeaturesAtPixelCornersColouredByDepthSource) {
  msg::SelectedFeatures s;
  s.trace().exposure_ns(7);
  auto obs = [](std::uint32_t cam, float u, float v, msg::DepthStatus st) {
    msg::Observation o;
    o.camera_index(cam);
    o.u(u);
    o.v(v);
    o.depth_status(st);
    return o;
  };
  s.observations({obs(0, 10, 20, msg::DEPTH_OK), obs(1, 5, 5, msg::DEPTH_OK), obs(0, 99.5f, 0, msg::DEPTH_NO_RETURN)});
  const json j = json::parse(image_annotations(s, 0, 0.5));
  ASSERT_EQ(j["points"].size(), 1u);
  const json& a = j["points"][0];
  EXPECT_EQ(a["type"], 1);  // POINTS
  ASSERT_EQ(a["points"].size(), 2u);
  EXPECT_DOUBLE_EQ(a["points"][0]["x"].get<double>(), 5.25);  // (10 + 0.5) * 0.5
  EXPECT_DOUBLE_EQ(a["points"][0]["y"].get<double>(), 10.25);
  EXPECT_DOUBLE_EQ(a["points"][1]["x"].get<double>(), 50.0);
  ASSERT_EQ(a["outline_colors"].size(), 2u);
  EXPECT_DOUBLE_EQ(a["outline_colors"][0]["g"].get<double>(), DepthColours::kLidar[1]);
  EXPECT_DOUBLE_EQ(a["outline_colors"][1]["r"].get<double>(), DepthColours::kNoDepth[0]);
  EXPECT_EQ(a["timestamp"]["nsec"], 7);
  EXPECT_TRUE(j["circles"].empty());
  EXPECT_TRUE(j["texts"].empty());
  EXPECT_EQ(json::parse(image_annotations(s, 3, 1.0))["points"][0]["points"].size(), 0u);
}

// Every field a converted message carries is declared by the schema we advertise.
void expect_fields_declared(const json& schema, const json& value, const std::string& path) {
  if (value.is_object()) {
    ASSERT_TRUE(schema.contains("properties")) << path;
    for (const auto& [k, v] : value.items()) {
      ASSERT_TRUE(schema["properties"].contains(k)) << path << "." << k << " not in the advertised schema";
      expect_fields_declared(schema["properties"][k], v, path + "." + k);
    }
  } else if (value.is_array() && !value.empty()) {
    expect_fields_declared(schema["items"], value[0], path + "[0]");
  }
}

TEST(FoxgloveConvert, AdvertisedJsonSchemasDeclareEveryFieldSent) {
  msg::RigCalibration cal;
  msg::CameraCalibration cam;
  cam.name("cam0");
  cam.T_rig_cam().rotation().w(1);
  cal.cameras({cam});
  msg::SelectedFeatures sel;
  msg::Observation o;
  sel.observations({o});
  MapCloud map;
  Trajectory traj;
  traj.add(pose(1, 1, 1));
  const std::uint8_t jpg[3] = {1, 2, 3};
  const std::pair<const char*, std::string> cases[] = {
      {kPoseInFrame, pose_in_frame(pose(1, 2, 3), "world")},
      {kPosesInFrame, traj.poses_in_frame("world")},
      {kFrameTransform, frame_transform(1, "a", "b", pose(1, 2, 3).T_world_rig())},
      {kFrameTransforms, camera_transforms(cal, "rig")},
      {kPointCloud, map.point_cloud("world")},
      {kImageAnnotations, image_annotations(sel, 0, 1.0)},
      {kCompressedImage, compressed_image(1, "cam0", "jpeg", jpg)},
      {kSceneUpdate, camera_scene(cal)},
  };
  for (const auto& [name, text] : cases) {
    const std::string schema_text = json_schema(name);
    ASSERT_FALSE(schema_text.empty()) << name;
    const json schema = json::parse(schema_text);
    EXPECT_EQ(schema["title"], name);
    expect_fields_declared(schema, json::parse(text), name);
  }
  EXPECT_TRUE(json_schema("foxglove.Nothing").empty());
}

msg::Image image(const std::string& encoding, std::uint32_t w, std::uint32_t h, int channels) {
  msg::Image im;
  im.encoding(encoding);
  im.width(w);
  im.height(h);
  im.step(w * channels);
  std::vector<std::uint8_t> d(static_cast<std::size_t>(w) * h * channels);
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) d[(y * w + x) * channels + c] = static_cast<std::uint8_t>(c == 0 ? x / 3 : c * 100);
  im.data(std::move(d));
  return im;
}

TEST(Thumbnail, Mono8IsBoxScaledToTheWidthAndDecodesToTheSourceAverages) {
  const msg::Image im = image("mono8", 640, 480, 1);
  auto t = make_thumbnail(im, 320);
  ASSERT_TRUE(t.ok()) << t.message();
  EXPECT_EQ(t->format, "jpeg");
  EXPECT_DOUBLE_EQ(t->scale, 0.5);
  const cv::Mat d = cv::imdecode(t->data, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d.cols, 320);
  EXPECT_EQ(d.rows, 240);
  EXPECT_EQ(d.channels(), 1);
  // pixel x of the thumbnail averages source columns 2x, 2x+1: (2x/3 + (2x+1)/3) / 2, truncated
  double worst = 0;
  for (int x = 0; x < 320; x += 7) {
    const int expected = ((2 * x) / 3 + (2 * x + 1) / 3) / 2;
    worst = std::max(worst, std::abs(static_cast<double>(d.at<std::uint8_t>(120, x)) - expected));
  }
  EXPECT_LE(worst, 2.0);  // JPEG quality 80 on a smooth ramp (measured 1)
}

TEST(Thumbnail, Bgr8BecomesRgbAndSmallImagesKeepTheirSize) {
  msg::Image im = image("bgr8", 100, 60, 3);  // B = x/3, G = 100, R = 200
  auto t = make_thumbnail(im, 320);
  ASSERT_TRUE(t.ok()) << t.message();
  EXPECT_DOUBLE_EQ(t->scale, 1.0);
  const cv::Mat d = cv::imdecode(t->data, cv::IMREAD_COLOR);  // OpenCV gives BGR
  ASSERT_EQ(d.cols, 100);
  ASSERT_EQ(d.rows, 60);
  const cv::Vec3b px = d.at<cv::Vec3b>(30, 60);
  // measured: B exactly 20, every channel within 2 of (20, 100, 200); a swapped channel is off by 80..180
  EXPECT_NEAR(px[0], 20, 2);   // B
  EXPECT_NEAR(px[1], 100, 2);  // G
  EXPECT_NEAR(px[2], 200, 2);  // R
}

TEST(Thumbnail, CompressedImagesPassThroughAndBadImagesGetAnError) {
  msg::Image png;
  png.encoding("png");
  png.data({0x89, 'P', 'N', 'G'});
  auto t = make_thumbnail(png, 320);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->format, "png");
  EXPECT_EQ(t->data, png.data());

  msg::Image shorter = image("mono8", 64, 48, 1);
  auto d = shorter.data();
  d.resize(100);
  shorter.data(d);
  auto e = make_thumbnail(shorter, 32);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("step*height"), std::string::npos) << e.message();

  msg::Image weird = image("mono8", 8, 8, 1);
  weird.encoding("yuv422");
  auto w = make_thumbnail(weird, 32);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.message().find("'yuv422'"), std::string::npos) << w.message();

  msg::Image narrow = image("rgb8", 8, 8, 3);
  narrow.step(10);
  auto n = make_thumbnail(narrow, 32);
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.message().find("step 10"), std::string::npos) << n.message();
}

// ---------------------------------------------------------------- live converter

std::map<std::string, json> by_topic(const std::vector<LiveMessage>& ms) {
  std::map<std::string, json> out;
  for (const auto& m : ms) out[m.topic] = json::parse(m.payload);
  return out;
}

TEST(LiveConverter, FollowsTheCalibrationTheRunAndTheMapAndSendsAggregatesOnlyWhenChanged) {
  LiveConverter c({320, "world", "rig"});
  // Before a calibration: no camera, so no overlay.
  msg::SelectedFeatures sel;
  msg::Observation o;
  o.camera_index(0);
  o.u(100);
  o.v(50);
  sel.observations({o});
  EXPECT_TRUE(c.on_selected(sel).empty());
  msg::RigCalibration cal;
  msg::CameraCalibration wide, small;
  wide.name("front");
  wide.width(1616);  // -> thumbnails 1/6 (1616 / 320 rounded up)
  small.name("top");
  small.width(300);  // narrower than the thumbnails: scale 1
  cal.cameras({wide, small});
  const auto tf = by_topic(c.on_calibration(cal));
  ASSERT_TRUE(tf.count("live/tf/cameras"));
  EXPECT_EQ(tf.at("live/tf/cameras")["transforms"][1]["child_frame_id"], "top");
  ASSERT_EQ(c.cameras(), 2u);
  EXPECT_EQ(c.camera_name(1), "top");
  const auto feats = by_topic(c.on_selected(sel));
  ASSERT_EQ(feats.size(), 2u);
  EXPECT_DOUBLE_EQ(feats.at("live/cam/0/features")["points"][0]["points"][0]["x"].get<double>(), 100.5 / 6);
  EXPECT_TRUE(feats.at("live/cam/1/features")["points"][0]["points"].empty());

  // Poses: usable ones give live/pose and live/tf; the trajectory is sent once per change.
  EXPECT_TRUE(c.aggregates().empty());
  EXPECT_TRUE(c.on_pose(pose(1, 0, 0, msg::TRACKING_INITIALISING)).empty());
  EXPECT_TRUE(c.aggregates().empty()) << "an unusable pose changes no path";
  auto p1 = pose(2, 1, 2);
  p1.trace().frame_seq(5);
  const auto out = by_topic(c.on_pose(p1));
  EXPECT_EQ(out.size(), 2u);
  EXPECT_EQ(out.at("live/pose")["pose"]["position"]["y"].get<double>(), 2.0);
  EXPECT_EQ(out.at("live/tf")["child_frame_id"], "rig");
  auto agg = by_topic(c.aggregates());
  ASSERT_EQ(agg.size(), 1u);
  EXPECT_EQ(agg.at("live/trajectory")["poses"].size(), 1u);
  EXPECT_TRUE(c.aggregates().empty());
  auto p2 = pose(3, 2, 2);
  p2.trace().frame_seq(6);
  c.on_pose(p2);
  EXPECT_EQ(by_topic(c.aggregates()).at("live/trajectory")["poses"].size(), 2u);
  auto again = pose(4, 9, 9);
  again.trace().frame_seq(0);  // the replay restarted: a new path
  c.on_pose(again);
  EXPECT_EQ(c.trajectory_poses(), 1u);
  EXPECT_EQ(by_topic(c.aggregates()).at("live/trajectory")["poses"][0]["position"]["x"].get<double>(), 9.0);

  // The map: snapshot, then a delta; sent by aggregates().
  msg::MapPoints snap;
  snap.full_snapshot(true);
  snap.points({map_point(1, 0, 0, 0, true), map_point(2, 1, 0, 0, false)});
  c.on_map(snap);
  msg::MapPoints delta;
  delta.removed_ids({1});
  delta.points({map_point(3, 0, 1, 0, false)});
  c.on_map(delta);
  agg = by_topic(c.aggregates());
  ASSERT_TRUE(agg.count("live/map"));
  EXPECT_EQ(unbase64(agg.at("live/map")["data"].get<std::string>()).size(), 2u * 16u);
  EXPECT_EQ(c.map_points(), 2u);
  EXPECT_TRUE(c.aggregates().empty());

  // Thumbnails set the overlay scale; a camera the calibration does not name is an error.
  msg::Image im;
  im.encoding("mono8");
  im.width(1616);
  im.height(12);
  im.step(1616);
  im.data(std::vector<std::uint8_t>(1616 * 12, 90));
  auto t = c.thumbnail(0, im);
  ASSERT_TRUE(t.ok()) << t.message();
  EXPECT_EQ(t->topic, "live/cam/0/image");
  EXPECT_EQ(json::parse(t->payload)["frame_id"], "front");
  EXPECT_FALSE(c.thumbnail(2, im).ok());
  EXPECT_NE(c.thumbnail(2, im).message().find("camera 2"), std::string::npos);
}

TEST(LiveConverter, TheGroundTruthIsPutOntoTheEstimateAtItsFirstMetricPoseAndTheErrorFollows) {
  // Reference: 50 poses 10 ms apart along a curve. The estimate's world is the
  // reference's moved by A (a yaw of 90 deg and a shift), so every estimate
  // pose is A * G(t): the converted ground truth must be A * G for every pose.
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  A.translation() = Eigen::Vector3d(3, -1, 0.5);
  eval::Trajectory ref;
  ref.has_stamps = true;
  for (int i = 0; i < 50; ++i) {
    eval::StampedPose g;
    g.stamp = 1'000'000'000 + i * 10'000'000LL;
    g.T_world_body.linear() = Eigen::AngleAxisd(0.02 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    g.T_world_body.translation() = Eigen::Vector3d(0.1 * i, 0.01 * i * i, 0);
    ref.poses.push_back(g);
  }
  LiveConverter c;
  c.set_ground_truth(ref, 20);  // at most 20 of the 50 poses sent: every 3rd
  auto estimate = [&](int i, msg::TrackingState st, double off_x = 0) {
    Eigen::Isometry3d E = A * ref.poses[i].T_world_body;
    E.translation().x() += off_x;
    msg::RigPose p;
    p.trace().exposure_ns(ref.poses[i].stamp + 2'000'000);  // 2 ms off: within the 5 ms tolerance
    p.trace().frame_seq(static_cast<std::uint64_t>(i));
    p.T_world_rig(msg::to_msg(E));
    p.state(st);
    return p;
  };
  EXPECT_EQ(by_topic(c.on_pose(estimate(1, msg::TRACKING_UP_TO_SCALE))).count("live/ground_truth"), 0u)
      << "no alignment on an up-to-scale pose";
  EXPECT_FALSE(c.pose_error_m());
  const auto out = by_topic(c.on_pose(estimate(4, msg::TRACKING_METRIC)));
  ASSERT_EQ(out.count("live/ground_truth"), 1u);
  const json& gt = out.at("live/ground_truth");
  EXPECT_EQ(gt["frame_id"], "world");
  ASSERT_EQ(gt["poses"].size(), 17u);  // 0, 3, ..., 48
  double worst = 0;
  for (std::size_t k = 0; k < gt["poses"].size(); ++k) {
    const Eigen::Isometry3d E = A * ref.poses[3 * k].T_world_body;
    const json& p = gt["poses"][k];
    const Eigen::Vector3d t(p["position"]["x"].get<double>(), p["position"]["y"].get<double>(),
                            p["position"]["z"].get<double>());
    const Eigen::Quaterniond q(p["orientation"]["w"].get<double>(), p["orientation"]["x"].get<double>(),
                               p["orientation"]["y"].get<double>(), p["orientation"]["z"].get<double>());
    worst = std::max({worst, (t - E.translation()).norm(), q.angularDistance(Eigen::Quaterniond(E.linear()))});
  }
  EXPECT_LT(worst, 1e-12);
  ASSERT_TRUE(c.pose_error_m());
  EXPECT_LT(*c.pose_error_m(), 1e-12);
  // Later poses: the error is the drift from the alignment; the ground truth is not sent again.
  EXPECT_EQ(by_topic(c.on_pose(estimate(10, msg::TRACKING_METRIC, 0.25))).count("live/ground_truth"), 0u);
  EXPECT_NEAR(*c.pose_error_m(), 0.25, 1e-12);
  // A new run (the frame counter goes back) aligns again.
  EXPECT_EQ(by_topic(c.on_pose(estimate(0, msg::TRACKING_METRIC))).count("live/ground_truth"), 1u);
  // A pose with no reference within 5 ms (past the reference's end): no error for it.
  auto far = estimate(49, msg::TRACKING_METRIC, 9);
  far.trace().exposure_ns(ref.poses[49].stamp + 6'000'000);
  c.on_pose(far);
  EXPECT_LT(*c.pose_error_m(), 1e-12);
}

TEST(LiveConverter, TheCalibrationDrawsOneArrowAndLabelPerCameraInItsOwnFrame) {
  LiveConverter c;
  msg::RigCalibration cal;
  cal.stamp_ns(5);
  msg::CameraCalibration a, b;
  a.name("cam0");
  a.model("pinhole-radtan");
  b.name("cam1");
  b.model("equisolid");
  cal.cameras({a, b});
  const auto out = by_topic(c.on_calibration(cal));
  ASSERT_EQ(out.count("live/scene"), 1u);
  const json& scene = out.at("live/scene");
  ASSERT_EQ(scene["entities"].size(), 2u);
  EXPECT_EQ(scene["deletions"][0]["type"], 1);  // ALL: what an earlier calibration drew
  const json& e = scene["entities"][1];
  EXPECT_EQ(e["frame_id"], "cam1");
  EXPECT_EQ(e["id"], "camera/cam1");
  EXPECT_TRUE(e["frame_locked"].get<bool>());
  EXPECT_EQ(e["texts"][0]["text"], "cam1");
  EXPECT_EQ(e["metadata"][0]["value"], "equisolid");
  // The arrow's +x (Foxglove's arrow direction) onto the camera's optical axis +z.
  const json& q = e["arrows"][0]["pose"]["orientation"];
  const Eigen::Quaterniond r(q["w"].get<double>(), q["x"].get<double>(), q["y"].get<double>(), q["z"].get<double>());
  EXPECT_LT((r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_EQ(json::parse(json_schema(kSceneUpdate))["title"], kSceneUpdate);
}

TEST(LiveConverter, ConvertDecodesByTypeAndNamesTheTopicOfBytesThatDoNotDecode) {
  LiveConverter c;
  auto bytes = msg::encode(pose(7, 1, 1));
  ASSERT_TRUE(bytes.ok());
  auto out = c.convert("omnislam/rig/pose", msg::type_name_v<msg::RigPose>, *bytes);
  ASSERT_TRUE(out.ok()) << out.message();
  EXPECT_EQ(by_topic(*out).count("live/pose"), 1u);
  const std::vector<std::uint8_t> junk = {1, 2, 3};
  auto bad = c.convert("omnislam/rig/pose", msg::type_name_v<msg::RigPose>, junk);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("omnislam/rig/pose"), std::string::npos) << bad.message();
  auto other = c.convert("omnislam/rig/keyframe", msg::type_name_v<msg::Keyframe>, junk);
  ASSERT_TRUE(other.ok());
  EXPECT_TRUE(other->empty()) << "types the live view does not convert give nothing";
}

// ---------------------------------------------------------------- send queue

Outgoing binary(std::uint32_t channel, std::size_t bytes, int seq) {
  return Outgoing{false, channel, std::to_string(seq), std::make_shared<const std::string>(bytes, 'x')};
}
Outgoing text(const std::string& t) { return Outgoing{true, 0, t, nullptr}; }
std::vector<std::string> order(const SendQueue& q) {
  std::vector<std::string> v;
  for (const auto& m : q.messages()) v.push_back(m.text ? m.header : std::to_string(m.channel) + ":" + m.header);
  return v;
}

TEST(SendQueue, SupersededMessagesOfTheBulkiestChannelGoFirstAndEveryChannelKeepsItsNewest) {
  SendQueue q(4, 1 << 20);
  EXPECT_EQ(q.push(binary(1, 1000, 1)), 0u);  // image
  EXPECT_EQ(q.push(binary(2, 100, 1)), 0u);   // pose
  EXPECT_EQ(q.push(binary(1, 1000, 2)), 0u);
  EXPECT_EQ(q.push(binary(2, 100, 2)), 0u);
  EXPECT_EQ(q.push(binary(3, 5000, 1)), 1u);  // map: the oldest image goes, not the oldest message (a pose)
  EXPECT_EQ(order(q), (std::vector<std::string>{"2:1", "1:2", "2:2", "3:1"}));
  EXPECT_EQ(q.push(binary(2, 100, 3)), 1u);  // the map holds the most bytes but only its newest: a pose goes
  EXPECT_EQ(order(q), (std::vector<std::string>{"1:2", "2:2", "3:1", "2:3"}));
  EXPECT_EQ(q.bytes(), 1000u + 5000u + 2 * 100u + 4u);  // + the four one-byte headers
  // Every channel down to its newest: the oldest of the bulkiest channel.
  SendQueue r(2, 1 << 20);
  r.push(binary(1, 10, 1));
  r.push(binary(2, 500, 1));
  EXPECT_EQ(r.push(binary(3, 20, 1)), 1u);
  EXPECT_EQ(order(r), (std::vector<std::string>{"1:1", "3:1"}));
}

TEST(SendQueue, ControlMessagesAreNeverDroppedAndAMessageOverTheByteLimitStillGoesAlone) {
  SendQueue q(2, 1024);
  q.push(text("advertise"));
  q.push(text("status"));
  EXPECT_EQ(q.push(text("status2")), 0u) << "control messages are never dropped, even over the count";
  EXPECT_EQ(q.push(binary(1, 4096, 1)), 0u) << "one binary message is always kept";
  EXPECT_EQ(order(q), (std::vector<std::string>{"advertise", "status", "status2", "1:1"}));
  EXPECT_EQ(q.push(binary(2, 10, 1)), 1u);  // over the bytes: the big one goes, the text stays
  EXPECT_EQ(order(q), (std::vector<std::string>{"advertise", "status", "status2", "2:1"}));
  EXPECT_EQ(q.pop().header, "advertise");
  EXPECT_EQ(q.bytes(), std::string("status").size() + std::string("status2").size() + 1 + 10);
  q.clear();
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.bytes(), 0u);
}

// The live view's traffic per frame (tests/live_view, ladybug5 x0.25 with raw
// images): 6 raw images and 6 thumbnails, 12 feature annotations, the pose,
// its JSON form and the transform, the map every 5th frame, statistics every
// 6th: 27 to 29 messages. The client reads `reads` messages per frame, spread
// over the burst, fewer than arrive: it lags.
struct Traffic {
  std::size_t poses_sent = 0, poses_received = 0, maps_sent = 0, maps_received = 0, dropped = 0;
  int last_map_sent = -1, last_map_received = -1;
};
template <class Queue>
Traffic lagging_client(Queue& q, int frames, int reads, std::uint64_t seed) {
  enum : std::uint32_t { kPose = 1, kLivePose = 2, kTf = 3, kMap = 4, kStats = 5, kImage = 10, kThumb = 20, kFeat = 30 };
  std::uint64_t s = seed;
  auto jitter = [&](std::size_t n) {  // sizes vary a little, as real messages do
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return n + (s >> 33) % (n / 4 + 1);
  };
  auto uniform = [&](std::size_t lo, std::size_t hi) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (s >> 33) % (hi - lo + 1);
  };
  Traffic t;
  auto pop = [&] {
    if (q.empty()) return;
    const Outgoing m = q.pop();
    if (m.channel == kPose) ++t.poses_received;
    if (m.channel == kMap) ++t.maps_received, t.last_map_received = std::stoi(m.header);
  };
  for (int f = 0; f < frames; ++f) {
    std::vector<Outgoing> burst;
    for (std::uint32_t c = 0; c < 6; ++c) {
      burst.push_back(binary(kImage + c, jitter(124000), f));
      burst.push_back(binary(kFeat + c, jitter(3000), f));
      burst.push_back(binary(kThumb + c, jitter(9000), f));
      burst.push_back(binary(kFeat + 6 + c, jitter(6000), f));
    }
    burst.push_back(binary(kPose, 380, f));
    burst.push_back(binary(kLivePose, jitter(250), f));
    burst.push_back(binary(kTf, jitter(700), f));
    if (f % 5 == 0) burst.push_back(binary(kMap, jitter(200000), f)), ++t.maps_sent, t.last_map_sent = f;
    if (f % 6 == 0) burst.push_back(binary(kStats, jitter(1500), f));
    ++t.poses_sent;
    // About `reads` reads (+-50 %, a client's pace varies) spread over the burst.
    const std::size_t n = burst.size();
    const std::size_t k = uniform(static_cast<std::size_t>(reads) / 2, static_cast<std::size_t>(reads) * 3 / 2);
    for (std::size_t i = 0; i < n; ++i) {
      t.dropped += q.push(std::move(burst[i]));
      for (std::size_t r = i * k / n; r < (i + 1) * k / n; ++r) pop();
    }
  }
  while (!q.empty()) pop();
  return t;
}

/// The queue this one replaced: over a limit, the oldest binary message goes.
struct DropOldestQueue {
  std::size_t max_messages, max_bytes, bytes = 0;
  std::deque<Outgoing> queue;
  std::size_t push(Outgoing m) {
    bytes += m.size();
    queue.push_back(std::move(m));
    std::size_t n = 0;
    while (queue.size() > 1 && (queue.size() > max_messages || bytes > max_bytes)) {
      bytes -= queue.front().size();
      queue.pop_front();
      ++n;
    }
    return n;
  }
  Outgoing pop() {
    Outgoing m = std::move(queue.front());
    queue.pop_front();
    bytes -= m.size();
    return m;
  }
  bool empty() const { return queue.empty(); }
};

TEST(SendQueue, ALaggingClientOfTheLiveViewLosesImagesButNoPoseAndNotTheNewestMap) {
  // 60 frames = 10 s at the reference rig's 6 Hz; the test's queue of 32 messages and the default 256;
  // the client reading about half and a quarter of what arrives (its pace varies per frame, by seed).
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    for (const std::size_t queue_messages : {32u, 256u}) {
      for (const int reads : {14, 7}) {
        SCOPED_TRACE("seed " + std::to_string(seed) + ", queue " + std::to_string(queue_messages) + ", reads " +
                     std::to_string(reads) + " of ~28 per frame");
        SendQueue q(queue_messages, 32u << 20);
        const Traffic t = lagging_client(q, 60, reads, seed);
        DropOldestQueue fifo{queue_messages, 32u << 20, 0, {}};
        const Traffic ref = lagging_client(fifo, 60, reads, seed);
        EXPECT_GT(t.dropped, 0u) << "the client lags: something must be dropped";
        EXPECT_GT(ref.poses_sent - ref.poses_received, 0u) << "dropping the oldest loses poses here";
        EXPECT_EQ(t.poses_received, t.poses_sent) << "no pose lost while images can go";
        // The map comes every 5th frame; the newest map is never dropped, so a map is lost only
        // when a newer one is queued behind it, and the last one arrives.
        EXPECT_GE(t.maps_received, 1u);
        EXPECT_EQ(t.last_map_received, t.last_map_sent);
        std::printf("seed %llu queue %3zu reads %2d/frame: poses %zu/%zu (drop-oldest %zu/%zu), maps %zu/%zu (%zu/%zu), "
                    "dropped %zu (%zu)\n",
                    static_cast<unsigned long long>(seed), queue_messages, reads, t.poses_received, t.poses_sent,
                    ref.poses_received, ref.poses_sent, t.maps_received, t.maps_sent, ref.maps_received, ref.maps_sent,
                    t.dropped, ref.dropped);
      }
    }
  }
}

}  // namespace
}  // namespace omnislam::live
