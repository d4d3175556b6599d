// Reads an MCAP file with the official readers (@mcap/core: the indexed reader
// through the summary and chunk indexes, and the streaming reader over every
// record with CRC checks) and decodes every ros2msg/cdr message with
// @foxglove/rosmsg2-serialization. Prints one JSON object on stdout:
//   {profile, library, statistics, channels: [{id, topic, schema, schema_encoding,
//    message_encoding, metadata, count, log_times: [ns...]}], chunks, stream_messages,
//    dump: {topic: [decoded message...]}}
// Usage: node mcap_check.mjs FILE [--dump TOPIC]... [--stream-only]
// Exits 1 with the reader's error on stderr when the file does not read.
import { readFileSync } from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse as parseMsg } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";

const args = process.argv.slice(2);
const file = args[0];
const dumpTopics = new Set();
let streamOnly = false;
for (let i = 1; i < args.length; ++i) {
  if (args[i] === "--dump") dumpTopics.add(args[++i]);
  else if (args[i] === "--stream-only") streamOnly = true;
}
const bytes = new Uint8Array(readFileSync(file));
const decompressHandlers = { zstd: (buf, size) => decompress(buf, new Uint8Array(Number(size))) };
const json = (v) => JSON.stringify(v, (k, x) => (typeof x === "bigint" ? Number(x) : x));

function decoderFor(schema) {
  if (!schema || schema.encoding !== "ros2msg") return null;
  const text = new TextDecoder().decode(schema.data);
  return new MessageReader(parseMsg(text, { ros2: true }));
}

const out = { channels: [], dump: {} };
// Streaming reader: every record in order, CRCs of chunks and data section checked.
{
  const r = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  r.append(bytes);
  const schemas = new Map(), channels = new Map(), decoders = new Map();
  let messages = 0, chunks = 0, footer = false, dataEnd = false;
  for (let rec; (rec = r.nextRecord()); ) {
    if (rec.type === "Header") { out.profile = rec.profile; out.library = rec.library; }
    else if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") {
      channels.set(rec.id, rec);
      decoders.set(rec.id, rec.messageEncoding === "cdr" ? decoderFor(schemas.get(rec.schemaId)) : null);
    } else if (rec.type === "Chunk") ++chunks;
    else if (rec.type === "DataEnd") dataEnd = true;
    else if (rec.type === "Footer") footer = true;
    else if (rec.type === "Message") {
      ++messages;
      const d = decoders.get(rec.channelId);
      const decoded = d ? d.readMessage(rec.data) : null;  // throws on a message that does not match its schema
      const topic = channels.get(rec.channelId).topic;
      if (dumpTopics.has(topic)) (out.dump[topic] ??= []).push({ log_time: rec.logTime, publish_time: rec.publishTime, sequence: rec.sequence, message: decoded });
    }
  }
  out.stream = { messages, chunks, data_end: dataEnd, footer, done: r.done() };
  if (streamOnly) {
    out.channels = [...channels.values()].map((c) => ({ id: c.id, topic: c.topic }));
    process.stdout.write(json(out) + "\n");
    process.exit(0);
  }
}
// Indexed reader: summary, statistics, chunk indexes, messages in log-time order.
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
out.statistics = reader.statistics;
out.chunks = reader.chunkIndexes.length;
const counts = new Map(), times = new Map();
for await (const m of reader.readMessages()) {
  counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
  (times.get(m.channelId) ?? times.set(m.channelId, []).get(m.channelId)).push(m.logTime);
}
for (const [id, c] of reader.channelsById) {
  const s = reader.schemasById.get(c.schemaId);
  out.channels.push({
    id, topic: c.topic, schema: s?.name, schema_encoding: s?.encoding, message_encoding: c.messageEncoding,
    metadata: Object.fromEntries(c.metadata), count: counts.get(id) ?? 0, log_times: times.get(id) ?? [],
  });
}
process.stdout.write(json(out) + "\n");
