// Connects the official Foxglove WebSocket client (@foxglove/ws-protocol over
// the `ws` package) to a server, checks serverInfo and advertise, subscribes
// to TOPIC, decodes N messages with @foxglove/rosmsg2-serialization against
// the advertised ros2msg schema, and prints one JSON object:
//   {serverInfo, channels: [{id, topic, schemaName, encoding, schemaEncoding}],
//    messages: [{timestamp, message}], statuses: [...], times: [ns...]}
// Options: --garbage  first sends text that is not JSON, an unknown op, a
//                     subscribe to an unknown channel and a binary frame (the
//                     server must answer with status messages and keep serving);
//          --unsubscribe  unsubscribes after the N messages and reports any message after it.
// TOPIC "*" subscribes to every channel and decodes nothing: it counts the
// messages per topic until N arrived in all (a live client for measurements;
// --seconds S waits at most S seconds instead of 30 and then reports what came).
// Usage: node ws_check.mjs URL TOPIC N [--garbage] [--unsubscribe] [--seconds S]; exits 1 on error or timeout.
import wsProtocol from "@foxglove/ws-protocol";
const { FoxgloveClient } = wsProtocol;
import WebSocket from "ws";
import { parse as parseMsg } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const [url, topic, nText, ...flags] = process.argv.slice(2);
const want = Number(nText);
const garbage = flags.includes("--garbage");
const unsub = flags.includes("--unsubscribe");
const json = (v) => JSON.stringify(v, (k, x) => (typeof x === "bigint" ? Number(x) : x));
const all = topic === "*";
const si = flags.indexOf("--seconds");
const seconds = si >= 0 ? Number(flags[si + 1]) : 30;
const out = { channels: [], messages: [], statuses: [], times: [], after_unsubscribe: 0, counts: {} };
const fail = (why) => { process.stderr.write(String(why) + "\n"); process.exit(1); };
setTimeout(() => (all ? finish() : fail("timeout: " + json({ got: out.messages.length, statuses: out.statuses }))), seconds * 1000);
const topics = new Map();
let total = 0;

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
let reader = null, subId = null, done = false;
client.on("error", (e) => fail("client error: " + (e?.message ?? e)));
client.on("close", () => { if (all) finish(); });  // the run ended
client.on("serverInfo", (i) => { out.serverInfo = i; });
client.on("status", (s) => { out.statuses.push(s); });
client.on("time", (t) => { if (out.times.length < 1000) out.times.push(t.timestamp); });
client.on("advertise", (channels) => {
  for (const c of channels) out.channels.push({ id: c.id, topic: c.topic, schemaName: c.schemaName, encoding: c.encoding, schemaEncoding: c.schemaEncoding });
  if (all) {
    for (const c of channels) topics.set(client.subscribe(c.id), c.topic);
    return;
  }
  const ch = channels.find((c) => c.topic === topic);
  if (!ch) fail("no channel " + topic + " advertised");
  reader = new MessageReader(parseMsg(ch.schema, { ros2: true }));
  if (garbage) {
    ws.send("this is not JSON {");
    ws.send(JSON.stringify({ op: "fly", to: "the moon" }));
    ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 77, channelId: 4242 }] }));
    ws.send(JSON.stringify({ op: "unsubscribe", subscriptionIds: [555] }));
    ws.send(new Uint8Array([1, 2, 3, 4]));
  }
  subId = client.subscribe(ch.id);
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  if (all) {
    const t = topics.get(subscriptionId);
    out.counts[t] = (out.counts[t] ?? 0) + 1;
    if (++total >= want) finish();
    return;
  }
  if (done) { out.after_unsubscribe++; return; }
  if (subscriptionId !== subId) fail("message for subscription " + subscriptionId);
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  out.messages.push({ timestamp, message: reader.readMessage(bytes) });
  if (out.messages.length >= want) {
    done = true;
    if (!unsub) finish();
    else { client.unsubscribe(subId); setTimeout(finish, 500); }
  }
});
function finish() {
  process.stdout.write(json(out) + "\n");
  client.close();
  process.exit(0);
}
