// A live-view client made of the official Foxglove WebSocket client
// (@foxglove/ws-protocol) and protobufjs, as Foxglove itself decodes protobuf channels.
//
//   node view_client.mjs ws://127.0.0.1:PORT [--count N] [--timeout S]
//
// Connects (retrying until the server is up), lists the advertised channels,
// subscribes to the pose, point-cloud, transform, scene and log channels of vehicle 0
// and to the raw `/v0/state`, decodes every message, and prints one JSON document on
// stdout once at least N poses and N clouds arrived. Exit 1 (with the reason on
// stderr) on timeout, on a decoding error, or if the server closes first.

import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";

const { FoxgloveClient } = wsProtocol;

const args = process.argv.slice(2);
const url = args[0];
if (!url || !url.startsWith("ws://")) {
  console.error("usage: node view_client.mjs ws://HOST:PORT [--count N] [--timeout S]");
  process.exit(2);
}
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  return i >= 0 ? Number(args[i + 1]) : dflt;
};
const count = opt("--count", 50);
const timeoutS = opt("--timeout", 60);

const WANTED = [
  "/foxglove/v0/pose",
  "/foxglove/v0/cloud",
  "/foxglove/v0/tf",
  "/foxglove/v0/camera_tf",
  "/foxglove/scene",
  "/foxglove/log",
  "/foxglove/v0/log",
  "/v0/state",
];

const out = { channels: [], pose: [], cloud: [], state: [], tf: 0, scene: [], log: [], statuses: [] };
const decoders = new Map(); // channel id -> { topic, decode }
let finished = false;

function fail(why) {
  if (finished) return;
  finished = true;
  console.error(`view_client: ${why}`);
  process.exit(1);
}
const timer = setTimeout(
  () => fail(`timeout after ${timeoutS} s: ${out.pose.length} poses, ${out.cloud.length} clouds`),
  timeoutS * 1000,
);

// A protobuf channel advertises its FileDescriptorSet, base64-encoded.
function protobufDecoder(channel) {
  const bytes = Buffer.from(channel.schema, "base64");
  const set = descriptor.FileDescriptorSet.decode(bytes);
  const root = protobuf.Root.fromDescriptor(set);
  const type = root.lookupType(channel.schemaName);
  return (data) =>
    type.toObject(type.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)), {
      longs: Number,
      defaults: true,
    });
}

// The raw State: 4-byte CDR encapsulation, Header (stamp u64, frame u64, seq u64,
// vehicle u32, frame_id u32), then position float64[3] (little endian).
function stateDecoder() {
  return (data) => {
    const v = new DataView(data.buffer, data.byteOffset, data.byteLength);
    if (v.getUint16(0) !== 0x0001) throw new Error("not little-endian plain CDR");
    const stamp = Number(v.getBigUint64(4, true));
    const p = [0, 1, 2].map((i) => v.getFloat64(4 + 32 + 8 * i, true));
    return { stamp, position: p };
  };
}

function done() {
  return out.pose.length >= count && out.cloud.length >= count && out.state.length >= count;
}

function finish(client) {
  if (finished) return;
  finished = true;
  clearTimeout(timer);
  process.stdout.write(JSON.stringify(out) + "\n");
  client.close();
  process.exit(0);
}

// google.protobuf.Timestamp, field names as in the .proto (protobufjs keeps them).
const ts = (t) => (t ? Number(t.seconds) * 1e9 + Number(t.nanos) : null);

// The Foxglove SDK's server speaks `foxglove.sdk.v1`, which Foxglove states is the
// ws-protocol spec's `foxglove.websocket.v1` under a new name; the official client
// takes whichever subprotocol its WebSocket offers.
const SUBPROTOCOL = "foxglove.sdk.v1";

function connect() {
  const ws = new WebSocket(url, [SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  let opened = false;
  client.on("open", () => {
    opened = true;
  });
  client.on("error", (e) => {
    if (!opened) {
      // The server is not listening yet: try again shortly.
      setTimeout(connect, 100);
    } else {
      fail(`connection error: ${e?.message ?? e}`);
    }
  });
  client.on("close", () => {
    if (opened && !finished) {
      fail(`server closed the connection: ${out.pose.length} poses, ${out.cloud.length} clouds`);
    }
  });
  client.on("status", (s) => out.statuses.push(s.message));
  client.on("advertise", (channels) => {
    for (const c of channels) {
      out.channels.push({ topic: c.topic, encoding: c.encoding, schemaName: c.schemaName });
      if (!WANTED.includes(c.topic)) continue;
      try {
        const decode = c.encoding === "protobuf" ? protobufDecoder(c) : stateDecoder();
        const sub = client.subscribe(c.id);
        decoders.set(sub, { topic: c.topic, decode });
      } catch (e) {
        fail(`cannot build a decoder for ${c.topic} (${c.schemaName}): ${e.message}`);
      }
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const d = decoders.get(subscriptionId);
    if (!d || finished) return;
    let m;
    try {
      m = d.decode(data);
    } catch (e) {
      fail(`decoding a message of ${d.topic}: ${e.message}`);
      return;
    }
    const logTime = Number(timestamp);
    switch (d.topic) {
      case "/foxglove/v0/pose":
        out.pose.push({
          logTime,
          stamp: ts(m.timestamp),
          frame: m.frame_id,
          position: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
          orientation: [m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w],
        });
        break;
      case "/foxglove/v0/cloud":
        out.cloud.push({
          logTime,
          stamp: ts(m.timestamp),
          frame: m.frame_id,
          points: m.point_stride > 0 ? m.data.length / m.point_stride : -1,
          stride: m.point_stride,
          fields: m.fields.map((f) => f.name),
        });
        break;
      case "/foxglove/v0/tf":
      case "/foxglove/v0/camera_tf":
        out.tf += 1;
        break;
      case "/foxglove/scene":
        out.scene.push(m.entities.length);
        break;
      case "/foxglove/log":
      case "/foxglove/v0/log":
        out.log.push({ name: m.name, message: m.message });
        break;
      case "/v0/state":
        out.state.push({ logTime, ...m });
        break;
    }
    if (done()) finish(client);
  });
}

connect();
