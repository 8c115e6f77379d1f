// An independent client of omnislam-live-bridge (tests/live_view): Foxglove's
// own @foxglove/ws-protocol client over the `ws` package.
//   node ws_client.js ws://127.0.0.1:PORT OUT.json --poses N [--timeout S]
// Lists the channels, subscribes to every one, decodes the CDR channels with
// @foxglove/omgidl-serialization from the OMG IDL schema each advertises,
// checks every JSON message of a foxglove.* channel against Foxglove's
// published JSON Schema (@foxglove/schemas), unsubscribes from one channel
// and counts what still arrives. Ends when N RigPoses and a message of every
// converted channel arrived (or at the timeout, or on SIGTERM) and writes OUT.json:
//   { channels, counts, poses: [{frame_seq, exposure_ns, state, t, q, num_inliers}],
//     live_poses: [...], schema_errors, decode_errors, after_unsubscribe, status }
"use strict";

const fs = require("fs");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const foxgloveSchemas = require("@foxglove/schemas/jsonschema");
const { validate } = require("./schema_check");

const [url, outPath, ...rest] = process.argv.slice(2);
if (!url || !outPath) {
  console.error("usage: node ws_client.js ws://HOST:PORT OUT.json --poses N [--timeout S]");
  process.exit(2);
}
const opt = (name, dflt) => {
  const i = rest.indexOf(name);
  return i >= 0 ? Number(rest[i + 1]) : dflt;
};
const expectedPoses = opt("--poses", 1);
const timeoutS = opt("--timeout", 120);

const out = {
  server: null,
  channels: [],
  counts: {},
  poses: [],
  live_poses: [],
  schema_errors: [],
  decode_errors: [],
  status: [],
  unsubscribed_topic: null,
  after_unsubscribe: 0,
};
const readers = new Map(); // channel id -> MessageReader
const subs = new Map(); // subscription id -> channel
const needConverted = ["live/pose", "live/trajectory", "live/tf", "live/tf/cameras", "live/scene", "live/map", "live/health",
  "live/stats", "live/cam/0/image", "live/cam/0/features"];
let unsubscribedAt = 0;
let unsubscribeSub = null;

const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
client.on("serverInfo", (info) => (out.server = info));
client.on("status", (s) => out.status.push(s));
client.on("error", (e) => out.status.push({ level: 2, message: String(e && e.message ? e.message : e) }));
client.on("advertise", (channels) => {
  for (const ch of channels) {
    out.channels.push({ id: ch.id, topic: ch.topic, encoding: ch.encoding, schemaName: ch.schemaName,
      schemaEncoding: ch.schemaEncoding });
    if (ch.encoding === "cdr") {
      try {
        readers.set(ch.id, new MessageReader(ch.schemaName, parseIDL(ch.schema)));
      } catch (e) {
        out.decode_errors.push(`${ch.topic}: schema ${ch.schemaName} does not parse: ${e.message}`);
        continue;
      }
    }
    const id = client.subscribe(ch.id);
    subs.set(id, ch);
  }
  console.log(`ws_client: subscribed to ${subs.size} channels`);
});

const big = (v) => (typeof v === "bigint" ? v.toString() : v);

client.on("message", ({ subscriptionId, data }) => {
  const ch = subs.get(subscriptionId);
  if (!ch) return;
  if (unsubscribeSub !== null && subscriptionId === unsubscribeSub && Date.now() - unsubscribedAt > 500) {
    out.after_unsubscribe++;
  }
  out.counts[ch.topic] = (out.counts[ch.topic] || 0) + 1;
  if (ch.encoding === "cdr") {
    let m;
    try {
      m = readers.get(ch.id).readMessage(data);
    } catch (e) {
      out.decode_errors.push(`${ch.topic}: ${e.message}`);
      return;
    }
    if (ch.topic === "omnislam/rig/pose") {
      const T = m.T_world_rig;
      out.poses.push({
        frame_seq: big(m.trace.frame_seq),
        exposure_ns: big(m.trace.exposure_ns),
        state: m.state,
        t: [T.translation.x, T.translation.y, T.translation.z],
        q: [T.rotation.x, T.rotation.y, T.rotation.z, T.rotation.w],
        num_inliers: m.num_inliers,
      });
    }
    // Unsubscribe test: the first acknowledgement channel message ends its subscription.
    if (ch.topic === "omnislam/replay/ack" && unsubscribeSub === null) {
      unsubscribeSub = subscriptionId;
      unsubscribedAt = Date.now();
      out.unsubscribed_topic = ch.topic;
      client.unsubscribe(subscriptionId);
    }
  } else {
    let m;
    try {
      m = JSON.parse(new TextDecoder().decode(data));
    } catch (e) {
      out.decode_errors.push(`${ch.topic}: not JSON: ${e.message}`);
      return;
    }
    if (ch.schemaName.startsWith("foxglove.")) {
      const schema = foxgloveSchemas[ch.schemaName.slice("foxglove.".length)];
      if (!schema) out.schema_errors.push(`${ch.topic}: Foxglove has no schema ${ch.schemaName}`);
      else for (const e of validate(schema, m, ch.topic)) if (out.schema_errors.length < 50) out.schema_errors.push(e);
    }
    if (ch.topic === "live/pose") {
      const p = m.pose;
      out.live_poses.push({
        sec: m.timestamp.sec, nsec: m.timestamp.nsec, frame_id: m.frame_id,
        t: [p.position.x, p.position.y, p.position.z],
        q: [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w],
      });
    }
  }
  maybeDone();
});

function complete() {
  return out.poses.length >= expectedPoses && needConverted.every((t) => out.counts[t] > 0);
}
let finished = false;
function finish(code) {
  if (finished) return;
  finished = true;
  out.complete = complete();
  fs.writeFileSync(outPath, JSON.stringify(out, null, 1));
  const missing = needConverted.filter((t) => !(out.counts[t] > 0));
  console.log(`ws_client: ${out.poses.length} of ${expectedPoses} poses, ${out.channels.length} channels, ` +
    `${out.schema_errors.length} schema errors, ${out.decode_errors.length} decode errors` +
    (missing.length ? `; nothing received on ${missing.join(", ")}` : "") +
    `; messages per topic ${JSON.stringify(out.counts)}`);
  try { client.close(); } catch (e) {}
  process.exit(code);
}
let doneTimer = null;
function maybeDone() {
  // Linger 1 s after completion: messages arriving after the unsubscribe are counted.
  if (!doneTimer && complete()) doneTimer = setTimeout(() => finish(0), 1000);
}
setTimeout(() => finish(complete() ? 0 : 1), timeoutS * 1000);
// Stopped from outside (the test gave up waiting): say what was received.
process.on("SIGTERM", () => finish(complete() ? 0 : 1));
