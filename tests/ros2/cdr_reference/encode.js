// Independent reference for omnislam's ROS 2 CDR (tests/ros2/test_ros2_npm.cpp):
// Foxglove's ROS 2 serializer (@foxglove/rosmsg2-serialization) writes sample
// messages of every ROS 2 type omnislam speaks, from the published ROS 2
// Humble definitions that @foxglove/rosmsg-msgs-common ships (not ours).
// Prints one JSON array to stdout: [{type, message, cdr}], `cdr` the bytes in
// hex (4-byte encapsulation header included), `message` the values written
// (byte arrays as plain arrays, times as {sec, nanosec}).
//   node encode.js
"use strict";
const { MessageWriter } = require("@foxglove/rosmsg2-serialization");
const { ros2humble } = require("@foxglove/rosmsg-msgs-common");

// The root definition first, then every other definition of the distribution
// (the writer looks complex types up by name).
function definitions(type) {
  const root = ros2humble[type];
  if (!root) throw new Error(`encode.js: no ROS 2 Humble definition for ${type}`);
  return [root, ...Object.values(ros2humble).filter((d) => d.name !== type)];
}

const time = (sec, nanosec) => ({ sec, nanosec });
const header = (sec, nanosec, frame_id) => ({ stamp: time(sec, nanosec), frame_id });
const bytes = (n, seed) => Array.from({ length: n }, (_, i) => (i * 37 + seed) & 0xff);
const seq = (n, f) => Array.from({ length: n }, (_, i) => f(i));
const vec = (a) => ({ x: a, y: -a / 3, z: a * 1e-7 });
const quat = (a) => ({ x: 0.1 * a, y: -0.2, z: 0.3 + a, w: 0.9 });
const pose = (a) => ({ position: vec(a + 0.5), orientation: quat(a) });
const cov = (a) => seq(36, (i) => (i % 7 === 0 ? a + i : i * 1e-3 - a));
const transformStamped = (k) => ({
  header: header(1700000000 + k, 999999999 - k, k % 2 ? "map" : "odom"),
  child_frame_id: ["base_link", "camera_0_optical", "x"][k % 3],
  transform: { translation: vec(k + 1.25), rotation: quat(k) },
});

const cases = [
  ["sensor_msgs/Image", {
    header: header(1700000001, 123456789, "cam0"), height: 3, width: 5, encoding: "rgb8",
    is_bigendian: 0, step: 15, data: bytes(45, 3) }],
  ["sensor_msgs/Image", {
    header: header(-2, 7, ""), height: 0, width: 0, encoding: "mono16", is_bigendian: 1,
    step: 0, data: [] }],
  ["sensor_msgs/CompressedImage", {
    header: header(1700000002, 5, "camera_front"), format: "jpeg", data: bytes(17, 200) }],
  ["sensor_msgs/CameraInfo", {
    header: header(1700000003, 1, "cam1"), height: 480, width: 640, distortion_model: "plumb_bob",
    d: [0.1, -0.25, 0.001, 0.002, 0.03], k: seq(9, (i) => 100 + i * 1.5),
    r: seq(9, (i) => (i % 4 === 0 ? 1 : 0)), p: seq(12, (i) => -i * 0.75), binning_x: 2,
    binning_y: 3, roi: { x_offset: 4, y_offset: 5, height: 6, width: 7, do_rectify: true } }],
  ["sensor_msgs/CameraInfo", {
    header: header(0, 0, "c"), height: 1, width: 1, distortion_model: "equidistant", d: [],
    k: seq(9, () => 0), r: seq(9, () => 0), p: seq(12, () => 0), binning_x: 0, binning_y: 0,
    roi: { x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false } }],
  ["sensor_msgs/PointCloud2", {
    header: header(1700000004, 42, "lidar_top"), height: 1, width: 3,
    fields: [
      { name: "x", offset: 0, datatype: 7, count: 1 },
      { name: "y", offset: 4, datatype: 7, count: 1 },
      { name: "z", offset: 8, datatype: 7, count: 1 },
      { name: "intensity", offset: 12, datatype: 7, count: 1 },
      { name: "ring", offset: 16, datatype: 4, count: 1 },
      { name: "time", offset: 18, datatype: 7, count: 1 },
    ],
    is_bigendian: false, point_step: 22, row_step: 66, data: bytes(66, 9), is_dense: true }],
  ["geometry_msgs/PoseStamped", { header: header(1700000005, 500, "map"), pose: pose(2) }],
  ["geometry_msgs/PoseWithCovarianceStamped", {
    header: header(1700000006, 600, "map"), pose: { pose: pose(3), covariance: cov(0.5) } }],
  ["geometry_msgs/TransformStamped", transformStamped(1)],
  ["nav_msgs/Odometry", {
    header: header(1700000007, 700, "odom"), child_frame_id: "base_link",
    pose: { pose: pose(4), covariance: cov(1.5) },
    twist: { twist: { linear: vec(0.25), angular: vec(-0.125) }, covariance: cov(-2) } }],
  ["tf2_msgs/TFMessage", { transforms: [transformStamped(0), transformStamped(1), transformStamped(2)] }],
  ["tf2_msgs/TFMessage", { transforms: [] }],
];

const out = cases.map(([type, message]) => {
  const cdr = new MessageWriter(definitions(type)).writeMessage(message);
  return { type, message, cdr: Buffer.from(cdr).toString("hex") };
});
process.stdout.write(JSON.stringify(out) + "\n");
