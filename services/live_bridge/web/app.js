// The live view page: a minimal foxglove.websocket.v1 client (subscribe to the
// bridge's JSON channels, decode Message Data frames) drawing on canvases.
// window.omnislamLive holds counters that tests read (tests/live_view).
"use strict";

const live = (window.omnislamLive = {
  connected: false,
  messages: 0,
  trajectoryPoses: 0,
  trajectoryDraws: 0,
  groundTruthPoses: 0,
  poseErrorM: null,
  mapPoints: 0,
  poses: 0,
  cameraImages: {},
  cameraOverlays: {},
  healthServices: 0,
  stats: null,
});

const $ = (id) => document.getElementById(id);
const channels = new Map(); // channel id -> channel
const bySubscription = new Map(); // subscription id -> topic
let nextSubscription = 1;
const state = { trajectory: [], groundTruth: [], pose: null, map: null, health: new Map(), cameras: new Map() };

function wanted(topic) {
  return /^live\/(pose|trajectory|ground_truth|map|health|stats|cam\/\d+\/(image|features))$/.test(topic);
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/`, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => {
    live.connected = true;
    $("conn").textContent = "connected";
    $("conn").className = "";
  };
  ws.onclose = () => {
    live.connected = false;
    $("conn").textContent = "disconnected, retrying…";
    $("conn").className = "down";
    channels.clear();
    bySubscription.clear();
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data === "string") return onText(ws, JSON.parse(ev.data));
    const view = new DataView(ev.data);
    if (view.getUint8(0) !== 1) return; // only Message Data
    const topic = bySubscription.get(view.getUint32(1, true));
    if (!topic) return;
    const text = new TextDecoder().decode(new Uint8Array(ev.data, 13));
    live.messages++;
    onMessage(topic, JSON.parse(text));
  };
}

function onText(ws, m) {
  if (m.op === "advertise") {
    const subs = [];
    for (const c of m.channels) {
      channels.set(c.id, c);
      if (c.encoding === "json" && wanted(c.topic)) {
        const id = nextSubscription++;
        bySubscription.set(id, c.topic);
        subs.push({ id, channelId: c.id });
      }
    }
    if (subs.length) ws.send(JSON.stringify({ op: "subscribe", subscriptions: subs }));
  } else if (m.op === "status") {
    console.warn("bridge status:", m.message);
  }
}

function onMessage(topic, m) {
  if (topic === "live/pose") {
    state.pose = m.pose;
    live.poses++;
    drawTop();
  } else if (topic === "live/trajectory") {
    state.trajectory = m.poses;
    live.trajectoryPoses = m.poses.length;
    drawTop();
  } else if (topic === "live/ground_truth") {
    state.groundTruth = m.poses;
    live.groundTruthPoses = m.poses.length;
    $("gt-legend").style.display = "";
    drawTop();
  } else if (topic === "live/map") {
    state.map = decodeCloud(m);
    live.mapPoints = state.map.length / 4;
    $("map-points").textContent = live.mapPoints;
    drawTop();
  } else if (topic === "live/health") {
    state.health.set(m.service, { ...m, seen: Date.now() });
    live.healthServices = state.health.size;
    drawHealth();
  } else if (topic === "live/stats") {
    live.stats = m;
    drawStats(m);
  } else {
    const cam = /^live\/cam\/(\d+)\/(image|features)$/.exec(topic);
    if (cam) onCamera(Number(cam[1]), cam[2], m);
  }
}

function base64Bytes(s) {
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

// foxglove.PointCloud -> Float32Array [x, y, z, from_lidar, ...]
function decodeCloud(m) {
  const bytes = base64Bytes(m.data);
  const view = new DataView(bytes.buffer);
  const off = Object.fromEntries(m.fields.map((f) => [f.name, f.offset]));
  const n = Math.floor(bytes.length / m.point_stride);
  const out = new Float32Array(n * 4);
  for (let i = 0; i < n; i++) {
    const b = i * m.point_stride;
    out[4 * i] = view.getFloat32(b + off.x, true);
    out[4 * i + 1] = view.getFloat32(b + off.y, true);
    out[4 * i + 2] = view.getFloat32(b + off.z, true);
    out[4 * i + 3] = off.from_lidar !== undefined ? view.getFloat32(b + off.from_lidar, true) : 0;
  }
  return out;
}

function drawTop() {
  const canvas = $("top");
  const w = (canvas.width = canvas.clientWidth || 900);
  const h = canvas.height;
  const g = canvas.getContext("2d");
  g.fillStyle = "#101214";
  g.fillRect(0, 0, w, h);
  const pts = state.trajectory.map((p) => [p.position.x, p.position.y]);
  // The ground truth is fitted only where the run has been: the whole
  // reference would shrink a run that has just started to a dot.
  if (state.pose) pts.push([state.pose.position.x, state.pose.position.y]);
  // Fit the trajectory and the central 90 % of the map points (a few far
  // points would otherwise shrink the path to a dot).
  const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
  if (state.map && state.map.length >= 4) {
    const mx = [], my = [];
    for (let i = 0; i < state.map.length; i += 4) mx.push(state.map[i]), my.push(state.map[i + 1]);
    const q = (a, f) => a.sort((u, v) => u - v)[Math.floor(f * (a.length - 1))];
    xs.push(q(mx, 0.05), q(mx, 0.95));
    ys.push(q(my, 0.05), q(my, 0.95));
  }
  if (!xs.length) return;
  const lo = (a) => a.reduce((m, v) => Math.min(m, v), Infinity), hi = (a) => a.reduce((m, v) => Math.max(m, v), -Infinity);
  const x0 = lo(xs), x1 = hi(xs), y0 = lo(ys), y1 = hi(ys);
  const span = Math.max(x1 - x0, y1 - y0, 1);
  const s = (0.9 * Math.min(w, h)) / span;
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  const X = (x) => w / 2 + (x - cx) * s, Y = (y) => h / 2 - (y - cy) * s;
  // grid: 1 m (or 10 m) lines
  const step = span > 50 ? 10 : 1;
  g.strokeStyle = "#1f2429";
  g.lineWidth = 1;
  for (let x = Math.floor((cx - w / 2 / s) / step) * step; x < cx + w / 2 / s; x += step) {
    g.beginPath(); g.moveTo(X(x), 0); g.lineTo(X(x), h); g.stroke();
  }
  for (let y = Math.floor((cy - h / 2 / s) / step) * step; y < cy + h / 2 / s; y += step) {
    g.beginPath(); g.moveTo(0, Y(y)); g.lineTo(w, Y(y)); g.stroke();
  }
  if (state.map) {
    for (let i = 0; i < state.map.length; i += 4) {
      g.fillStyle = state.map[i + 3] > 0.5 ? "#1ad933" : "#ff8c00";
      g.fillRect(X(state.map[i]) - 1, Y(state.map[i + 1]) - 1, 2, 2);
    }
  }
  g.strokeStyle = "#4ea1ff";
  g.lineWidth = 2;
  g.beginPath();
  state.trajectory.forEach((p, i) => (i ? g.lineTo : g.moveTo).call(g, X(p.position.x), Y(p.position.y)));
  g.stroke();
  // Over the trajectory, dashed: an accurate run would otherwise hide it.
  if (state.groundTruth.length) {
    g.strokeStyle = "#e040fb";
    g.lineWidth = 2.5;
    g.setLineDash([6, 4]);
    g.beginPath();
    state.groundTruth.forEach((p, i) => (i ? g.lineTo : g.moveTo).call(g, X(p.position.x), Y(p.position.y)));
    g.stroke();
    g.setLineDash([]);
  }
  if (state.pose) {
    const q = state.pose.orientation;
    const yaw = Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
    const px = X(state.pose.position.x), py = Y(state.pose.position.y);
    g.fillStyle = "#fff";
    g.beginPath();
    g.moveTo(px + 10 * Math.cos(yaw), py - 10 * Math.sin(yaw));
    g.lineTo(px + 5 * Math.cos(yaw + 2.5), py - 5 * Math.sin(yaw + 2.5));
    g.lineTo(px + 5 * Math.cos(yaw - 2.5), py - 5 * Math.sin(yaw - 2.5));
    g.fill();
  }
  g.fillStyle = "#9aa5b1";
  g.fillText(`${step} m grid`, 8, h - 8);
  live.trajectoryDraws++;
}

function cameraPanel(i) {
  let c = state.cameras.get(i);
  if (c) return c;
  const div = document.createElement("div");
  div.className = "cam";
  div.dataset.camera = i;
  const canvas = document.createElement("canvas");
  canvas.width = 320;
  canvas.height = 240;
  const label = document.createElement("div");
  label.textContent = `camera ${i}`;
  div.append(canvas, label);
  // keep the panels in camera order
  const panels = [...$("cameras").children];
  const after = panels.find((p) => Number(p.dataset.camera) > i);
  $("cameras").insertBefore(div, after || null);
  c = { canvas, label, image: null, overlay: null, frames: 0, features: 0 };
  state.cameras.set(i, c);
  return c;
}

function onCamera(i, kind, m) {
  const c = cameraPanel(i);
  if (kind === "image") {
    const img = new Image();
    img.onload = () => {
      c.image = img;
      c.frames++;
      live.cameraImages[i] = (live.cameraImages[i] || 0) + 1;
      drawCamera(i, c);
    };
    img.src = `data:image/${m.format};base64,${m.data}`;
    c.frameId = m.frame_id;
  } else {
    c.overlay = m;
    live.cameraOverlays[i] = (live.cameraOverlays[i] || 0) + 1;
    drawCamera(i, c);
  }
}

function drawCamera(i, c) {
  const g = c.canvas.getContext("2d");
  if (c.image) {
    if (c.canvas.width !== c.image.width || c.canvas.height !== c.image.height) {
      c.canvas.width = c.image.width;
      c.canvas.height = c.image.height;
    }
    g.drawImage(c.image, 0, 0);
  }
  let n = 0, lidar = 0;
  if (c.overlay) {
    for (const a of c.overlay.points) {
      a.points.forEach((p, k) => {
        const col = a.outline_colors[k] || a.outline_color;
        g.fillStyle = `rgba(${col.r * 255},${col.g * 255},${col.b * 255},${col.a})`;
        g.fillRect(p.x - 1.5, p.y - 1.5, 3, 3);
        n++;
        if (col.g > col.r) lidar++;
      });
    }
  }
  c.label.textContent = `camera ${i} ${c.frameId || ""}: ${n} features, ${lidar} with LiDAR depth, ${c.frames} frames`;
}

function drawHealth() {
  const rows = [...state.health.values()].sort((a, b) => a.service.localeCompare(b.service));
  $("health").innerHTML = "";
  const now = Date.now();
  for (const h of rows) {
    const tr = document.createElement("tr");
    const counters = Object.entries(h.counters).map(([k, v]) => `${k} ${v}`).join(", ");
    const cells = [h.service, h.state, `${h.host} / ${h.pid}`, counters, h.last_error, `${((now - h.seen) / 1000).toFixed(0)} s`];
    cells.forEach((text, k) => {
      const td = document.createElement("td");
      td.textContent = text;
      if (k === 1) td.className = text;
      tr.append(td);
    });
    $("health").append(tr);
  }
}

function drawStats(m) {
  const pose = m.topics["omnislam/rig/pose"];
  $("pose-hz").textContent = pose ? pose.hz.toFixed(1) : "0";
  $("latency").textContent = m.latency_ms.last.toFixed(1);
  $("latency-mean").textContent = m.latency_ms.mean.toFixed(1);
  $("state").textContent = m.tracking_state;
  $("poses").textContent = m.poses;
  $("clients").textContent = m.clients;
  $("dropped").textContent = m.dropped;
  if (m.pose_error_m !== null && m.pose_error_m !== undefined) {
    $("error-box").style.display = "";
    $("pose-error").textContent = m.pose_error_m.toFixed(3);
    live.poseErrorM = m.pose_error_m;
  }
  $("stages").textContent =
    "last pose, ms after the first stage: " + m.last_pose_stages_ms.map((s) => `${s.stage} ${s.ms.toFixed(1)}`).join(" · ");
  $("topics").innerHTML = "";
  for (const [topic, r] of Object.entries(m.topics)) {
    const tr = document.createElement("tr");
    [topic, r.hz.toFixed(1), r.count].forEach((t) => {
      const td = document.createElement("td");
      td.textContent = t;
      tr.append(td);
    });
    $("topics").append(tr);
  }
  drawHealth(); // refresh the ages
}

connect();
