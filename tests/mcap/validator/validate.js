#!/usr/bin/env node
// Independent check of an MCAP file written by omnislam, with Foxglove's
// libraries (not our C++ reader):
//   node validate.js FILE.mcap EXPECTED.json
// 1. McapStreamReader parses every record from the magic to the footer and
//    checks every chunk CRC; the data section CRC (DataEnd) is recomputed.
// 2. McapIndexedReader opens the file through its summary (footer, summary
//    offsets, chunk indexes, message indexes) and reads every message.
// 3. Every message is decoded from CDR with the channel's omgidl schema
//    (@foxglove/omgidl-parser + omgidl-serialization) and compared with the
//    values the C++ test wrote into EXPECTED.json:
//    { "message_count": N, "compression": "zstd",
//      "topics": { "<topic>": { "schema": "omnislam::msg::Image", "count": n,
//                               "messages": [ { "<field path>": value, ... } ] } } }
//    Field paths: "trace.exposure_ns", "data.length", "data[5]", "xyz[2]".
//    Integers (64-bit included) are compared as decimal strings, floats with
//    a relative tolerance of 1e-6.
"use strict";
const fs = require("fs");
const fsp = require("fs/promises");
const { McapStreamReader, McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const { crc32 } = require("@foxglove/crc");
const zstd = require("@foxglove/wasm-zstd");
const lz4 = require("@foxglove/wasm-lz4");

const failures = [];
function check(ok, message) {
  if (!ok) failures.push(message);
  return ok;
}

function getPath(value, path) {
  const parts = path.match(/[^.[\]]+|\[\d+\]/g) || [];
  let v = value;
  for (const p of parts) {
    if (v === undefined || v === null) return undefined;
    if (p.startsWith("[")) v = v[Number(p.slice(1, -1))];
    else if (p === "length") v = v.length;
    else v = v[p];
  }
  return v;
}

function sameValue(actual, expected) {
  if (actual === undefined) return false;
  if (typeof expected === "number" && !Number.isInteger(expected)) {
    const a = Number(actual);
    return Math.abs(a - expected) <= 1e-6 * Math.max(1, Math.abs(expected));
  }
  if (typeof expected === "boolean") return actual === expected;
  return String(actual) === String(expected);
}

async function main() {
  const [file, expectedFile] = process.argv.slice(2);
  if (!file || !expectedFile) {
    console.error("usage: node validate.js FILE.mcap EXPECTED.json");
    process.exit(2);
  }
  const expected = JSON.parse(fs.readFileSync(expectedFile, "utf8"));
  await zstd.isLoaded;
  await lz4.isLoaded;
  const decompressHandlers = {
    zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
    lz4: (buffer, size) => lz4(buffer, Number(size)),
  };
  const bytes = new Uint8Array(fs.readFileSync(file));

  // 1. Every record, every chunk CRC.
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  const recordCounts = {};
  const channels = new Map();
  const schemas = new Map();
  const streamMessages = [];
  const compressions = new Set();
  let dataEndCrc;
  for (let r; (r = stream.nextRecord()); ) {
    recordCounts[r.type] = (recordCounts[r.type] || 0) + 1;
    if (r.type === "Schema") schemas.set(r.id, r);
    if (r.type === "Channel") channels.set(r.id, r);
    if (r.type === "Message") streamMessages.push(r);
    if (r.type === "DataEnd") dataEndCrc = r.dataSectionCrc;
  }
  check(stream.done(), `${file}: the stream reader did not reach the footer and trailing magic`);
  check(stream.bytesRemaining() === 0, `${file}: ${stream.bytesRemaining()} bytes after the footer`);
  // Chunks are not returned unless asked; count them again with includeChunks.
  const s2 = new McapStreamReader({ decompressHandlers, includeChunks: true });
  s2.append(bytes);
  let chunks = 0;
  for (let r; (r = s2.nextRecord()); ) {
    if (r.type === "Chunk") {
      ++chunks;
      compressions.add(r.compression === "" ? "none" : r.compression);
    }
  }

  // 2. Through the summary.
  const handle = await fsp.open(file, "r");
  const indexed = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers,
  });
  check(indexed.statistics !== undefined, `${file}: no Statistics record in the summary`);
  check(indexed.chunkIndexes.length === chunks,
    `${file}: ${indexed.chunkIndexes.length} chunk indexes for ${chunks} chunks`);
  if (indexed.dataSectionCrc !== undefined || dataEndCrc !== undefined) {
    const crc = crc32(bytes.subarray(0, Number(indexed.dataEndOffset)));
    check(dataEndCrc === 0 || crc === dataEndCrc,
      `${file}: data section CRC ${crc.toString(16)} != DataEnd ${dataEndCrc.toString(16)}`);
  }
  const indexedCounts = {};
  let indexedTotal = 0;
  let lastTime = -1n;
  for await (const m of indexed.readMessages({ validateCrcs: true })) {
    const topic = indexed.channelsById.get(m.channelId).topic;
    indexedCounts[topic] = (indexedCounts[topic] || 0) + 1;
    ++indexedTotal;
    check(m.logTime >= lastTime, `${file}: indexed messages out of log-time order`);
    lastTime = m.logTime;
  }
  await handle.close();
  const stats = indexed.statistics;
  if (stats) {
    check(Number(stats.messageCount) === streamMessages.length,
      `${file}: statistics count ${stats.messageCount} messages, the file has ${streamMessages.length}`);
    check(stats.chunkCount === chunks, `${file}: statistics count ${stats.chunkCount} chunks, found ${chunks}`);
    for (const [id, n] of stats.channelMessageCounts) {
      const topic = indexed.channelsById.get(id).topic;
      check(Number(n) === (indexedCounts[topic] || 0),
        `${file}: ${topic}: statistics say ${n} messages, the index gives ${indexedCounts[topic] || 0}`);
    }
  }
  check(indexedTotal === streamMessages.length,
    `${file}: ${indexedTotal} messages through the index, ${streamMessages.length} in the stream`);
  if (expected.message_count !== undefined) {
    check(streamMessages.length === expected.message_count,
      `${file}: ${streamMessages.length} messages, expected ${expected.message_count}`);
  }
  if (expected.compression !== undefined) {
    check(compressions.size === 1 && compressions.has(expected.compression),
      `${file}: chunk compression ${[...compressions].join(",")}, expected ${expected.compression}`);
  }

  // 3. Decode with the omgidl schemas and compare field values.
  const readers = new Map();
  const decodedByTopic = {};
  for (const m of streamMessages) {
    const ch = channels.get(m.channelId);
    if (!readers.has(ch.id)) {
      const schema = schemas.get(ch.schemaId);
      check(ch.messageEncoding === "cdr", `${ch.topic}: message encoding ${ch.messageEncoding}`);
      check(schema && schema.encoding === "omgidl", `${ch.topic}: schema encoding is not omgidl`);
      const text = new TextDecoder().decode(schema.data);
      readers.set(ch.id, new MessageReader(schema.name, parseIDL(text)));
    }
    (decodedByTopic[ch.topic] = decodedByTopic[ch.topic] || []).push(readers.get(ch.id).readMessage(m.data));
  }
  for (const [topic, exp] of Object.entries(expected.topics || {})) {
    const got = decodedByTopic[topic] || [];
    const ch = [...channels.values()].find((c) => c.topic === topic);
    if (!check(ch !== undefined, `${file}: no channel for topic ${topic}`)) continue;
    if (exp.schema) {
      const name = schemas.get(ch.schemaId).name;
      check(name === exp.schema, `${topic}: schema ${name}, expected ${exp.schema}`);
    }
    if (exp.count !== undefined) check(got.length === exp.count, `${topic}: ${got.length} messages, expected ${exp.count}`);
    (exp.messages || []).forEach((fields, i) => {
      if (!check(i < got.length, `${topic}: message ${i} missing`)) return;
      for (const [path, value] of Object.entries(fields)) {
        const actual = getPath(got[i], path);
        check(sameValue(actual, value),
          `${topic}: message ${i}: ${path} = ${String(actual)}, expected ${String(value)}`);
      }
    });
  }

  const summary = Object.entries(recordCounts).map(([k, v]) => `${k} ${v}`).join(", ");
  console.log(`${file}: records: ${summary}; chunks ${chunks} (${[...compressions].join(",")}); ` +
    `messages ${streamMessages.length}; topics ${Object.keys(decodedByTopic).length}`);
  if (failures.length) {
    for (const f of failures) console.log(`FAIL: ${f}`);
    process.exit(1);
  }
  console.log("validator: OK");
}

main().catch((e) => {
  console.log(`FAIL: ${e && e.stack ? e.stack : e}`);
  process.exit(1);
});
