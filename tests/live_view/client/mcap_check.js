// An independent reader of omnislam-convert --foxglove's output
// (tests/live_view): Foxglove's own MCAP library (@mcap/core through its
// summary, zstd by @foxglove/wasm-zstd), CDR decoded with
// @foxglove/omgidl-serialization from the IDL each channel carries, every
// JSON message of a foxglove.* channel checked against Foxglove's published
// JSON Schema (@foxglove/schemas).
//   node mcap_check.js FILE.mcap OUT.json
// OUT.json: { channels: [{topic, messageEncoding, schemaName, schemaEncoding}],
//   counts: {topic: n}, poses: [{frame_seq, exposure_ns, state, t, q, num_inliers}] (omnislam/rig/pose),
//   live_poses: [{sec, nsec, frame_id, t, q}] (live/pose), tf_cameras: [child frame ids],
//   map: {points, point_stride, fields} (the last live/map), feature_points: {topic: points},
//   images: {topic: {jpeg, png}}, schema_errors, decode_errors }
"use strict";

const fs = require("fs");
const fsp = require("fs/promises");
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const zstd = require("@foxglove/wasm-zstd");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const foxgloveSchemas = require("@foxglove/schemas/jsonschema");
const { validate } = require("./schema_check");

async function main() {
  const [file, outPath] = process.argv.slice(2);
  if (!file || !outPath) {
    console.error("usage: node mcap_check.js FILE.mcap OUT.json");
    process.exit(2);
  }
  await zstd.isLoaded;
  const handle = await fsp.open(file, "r");
  const reader = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers: { zstd: (buffer, size) => zstd.decompress(buffer, Number(size)) },
  });
  const out = { channels: [], counts: {}, poses: [], live_poses: [], tf_cameras: [], map: null, feature_points: {},
    images: {}, schema_errors: [], decode_errors: [] };
  const readers = new Map();
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    out.channels.push({ topic: ch.topic, messageEncoding: ch.messageEncoding, schemaName: schema ? schema.name : "",
      schemaEncoding: schema ? schema.encoding : "" });
    if (ch.messageEncoding === "cdr" && schema) {
      try {
        readers.set(id, new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data))));
      } catch (e) {
        out.decode_errors.push(`${ch.topic}: schema ${schema.name} does not parse: ${e.message}`);
      }
    }
  }
  const big = (v) => (typeof v === "bigint" ? v.toString() : v);
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    const schema = reader.schemasById.get(ch.schemaId);
    out.counts[ch.topic] = (out.counts[ch.topic] || 0) + 1;
    if (ch.messageEncoding === "cdr") {
      if (ch.topic !== "omnislam/rig/pose") continue;
      const p = readers.get(m.channelId).readMessage(m.data);
      const T = p.T_world_rig;
      out.poses.push({ frame_seq: big(p.trace.frame_seq), exposure_ns: big(p.trace.exposure_ns), state: p.state,
        t: [T.translation.x, T.translation.y, T.translation.z],
        q: [T.rotation.x, T.rotation.y, T.rotation.z, T.rotation.w], num_inliers: p.num_inliers });
      continue;
    }
    let j;
    try {
      j = JSON.parse(new TextDecoder().decode(m.data));
    } catch (e) {
      out.decode_errors.push(`${ch.topic}: not JSON: ${e.message}`);
      continue;
    }
    if (schema.name.startsWith("foxglove.")) {
      const s = foxgloveSchemas[schema.name.slice("foxglove.".length)];
      if (!s) out.schema_errors.push(`${ch.topic}: Foxglove has no schema ${schema.name}`);
      else for (const e of validate(s, j, ch.topic)) if (out.schema_errors.length < 50) out.schema_errors.push(e);
    }
    if (ch.topic === "live/pose") {
      const p = j.pose;
      out.live_poses.push({ sec: j.timestamp.sec, nsec: j.timestamp.nsec, frame_id: j.frame_id,
        t: [p.position.x, p.position.y, p.position.z], q: [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w] });
    } else if (ch.topic === "live/tf/cameras") {
      out.tf_cameras = j.transforms.map((t) => t.child_frame_id);
    } else if (ch.topic === "live/map") {
      out.map = { points: Buffer.from(j.data, "base64").length / j.point_stride, point_stride: j.point_stride,
        fields: j.fields.map((f) => f.name) };
    } else if (/^live\/cam\/[0-9]+\/features$/.test(ch.topic)) {
      out.feature_points[ch.topic] = (out.feature_points[ch.topic] || 0) + j.points.reduce((n, a) => n + a.points.length, 0);
    } else if (/^live\/cam\/[0-9]+\/image$/.test(ch.topic)) {
      const b = Buffer.from(j.data, "base64");
      const kind = b[0] === 0xff && b[1] === 0xd8 ? "jpeg" : b[0] === 0x89 && b[1] === 0x50 ? "png" : "other";
      const e = (out.images[ch.topic] = out.images[ch.topic] || { jpeg: 0, png: 0, other: 0, format_mismatch: 0 });
      ++e[kind];
      if (kind !== j.format) ++e.format_mismatch;
    }
  }
  await handle.close();
  fs.writeFileSync(outPath, JSON.stringify(out, null, 1));
  console.log(`mcap_check: ${out.channels.length} channels, ${out.poses.length} poses, ${out.live_poses.length} ` +
    `live/pose, ${out.schema_errors.length} schema errors, ${out.decode_errors.length} decode errors`);
}

main().catch((e) => {
  console.error(`mcap_check: ${e.stack || e}`);
  process.exit(1);
});
