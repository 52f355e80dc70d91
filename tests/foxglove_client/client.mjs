// A Foxglove WebSocket client made of Foxglove's own libraries, for the tests:
// @foxglove/ws-protocol's FoxgloveClient over `ws`, messages decoded by what the Foxglove
// app uses (ros2msg: @foxglove/rosmsg + @foxglove/rosmsg2-serialization; protobuf:
// protobufjs from the channel's FileDescriptorSet).
//
//   node client.mjs URL [--get NAME] [--set NAME=VALUE] [--for SECONDS] [--summary]
//
// Prints one JSON object per line on stdout: {"op":"serverInfo",...}, {"op":"advertise",
// "channels":[...]} (every channel, with its schema), then {"op":"message","topic",
// "logTime","data","raw"} for each message (raw: base64 of the payload), {"op":"time"},
// {"op":"parameterValues"}, {"op":"status"}. It subscribes to every channel advertised and
// ends (exit 0) when the server closes the connection, or after --for SECONDS; exit 1 on an
// error. --get subscribes to a parameter's updates and asks for it; --set sets it (a value
// that reads as a number is sent as a float64, anything else as a string). --summary: decode
// every message but print only {"op":"summary","counts":{topic: n}} at the end (benchmarks).
import wsProtocol from "@foxglove/ws-protocol";
import { parse as parseRosMsg } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const [url, ...rest] = process.argv.slice(2);
if (!url) {
  console.error("usage: node client.mjs URL [--set NAME=VALUE]");
  process.exit(2);
}
const sets = [];
const gets = [];
let seconds = 0;
let summary = false;
const counts = {};
for (let i = 0; i < rest.length; i++) {
  if (rest[i] === "--set") {
    const [name, text] = rest[++i].split("=");
    const n = Number(text);
    sets.push(Number.isFinite(n) ? { name, value: n, type: "float64" } : { name, value: text });
  } else if (rest[i] === "--get") {
    gets.push(rest[++i]);
  } else if (rest[i] === "--summary") {
    summary = true;
  } else if (rest[i] === "--for") {
    seconds = Number(rest[++i]);
  } else {
    console.error(`unknown argument ${rest[i]}`);
    process.exit(2);
  }
}

const out = (obj) =>
  process.stdout.write(
    JSON.stringify(obj, (_k, v) => {
      if (typeof v === "bigint") return v.toString();
      if (ArrayBuffer.isView(v) && !(v instanceof DataView)) return Array.from(v, (x) =>
        typeof x === "bigint" ? x.toString() : x);
      return v;
    }) + "\n",
  );

function decoderFor(channel) {
  if (channel.encoding === "cdr" && channel.schemaEncoding === "ros2msg") {
    const reader = new MessageReader(parseRosMsg(channel.schema, { ros2: true }));
    return (bytes) => reader.readMessage(bytes);
  }
  if (channel.encoding === "protobuf") {
    const bin = Buffer.from(channel.schema, "base64");
    const set = descriptor.FileDescriptorSet.decode(bin);
    const root = protobuf.Root.fromDescriptor(set);
    const type = root.lookupType(channel.schemaName);
    return (bytes) =>
      type.toObject(type.decode(bytes), { longs: String, defaults: true, enums: String });
  }
  if (channel.encoding === "json") {
    const text = new TextDecoder();
    return (bytes) => JSON.parse(text.decode(bytes));
  }
  throw new Error(`no decoder for ${channel.topic}: ${channel.encoding}/${channel.schemaEncoding}`);
}

// The Foxglove SDK's server (foxglove-sdk 0.30) names the protocol "foxglove.sdk.v1", the
// same protocol as ws-protocol's "foxglove.websocket.v1" under a new name; FoxgloveClient
// leaves the choice to the socket (ws-protocol 0.7.5 on), so both are offered.
const client = new FoxgloveClient({
  ws: new WebSocket(url, ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});
const bySubscription = new Map();

client.on("serverInfo", (info) => {
  out({ op: "serverInfo", name: info.name, capabilities: info.capabilities });
  const names = [...gets, ...sets.map((p) => p.name)];
  if (names.length) {
    client.subscribeParameterUpdates(names);
    client.getParameters(names, "get");
  }
  if (sets.length) client.setParameters(sets, "set");
});
client.on("advertise", (channels) => {
  out({ op: "advertise", channels });
  for (const ch of channels) {
    const decode = decoderFor(ch);
    bySubscription.set(client.subscribe(ch.id), { topic: ch.topic, decode });
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const sub = bySubscription.get(subscriptionId);
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  if (summary) {
    sub.decode(bytes);
    counts[sub.topic] = (counts[sub.topic] ?? 0) + 1;
    return;
  }
  out({
    op: "message",
    topic: sub.topic,
    logTime: timestamp,
    data: sub.decode(bytes),
    raw: Buffer.from(bytes).toString("base64"),
  });
});
client.on("time", ({ timestamp }) => summary || out({ op: "time", timestamp }));
client.on("parameterValues", (p) => out({ op: "parameterValues", ...p }));
client.on("status", (s) => out({ op: "status", level: s.level, message: s.message }));
client.on("error", (e) => {
  console.error(`client error: ${e?.message ?? e}`);
  process.exitCode = 1;
});
client.on("close", () => {
  if (summary) out({ op: "summary", counts });
  process.exit(process.exitCode ?? 0);
});
if (seconds > 0) setTimeout(() => client.close(), seconds * 1000);
