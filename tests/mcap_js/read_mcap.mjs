// Reads an MCAP file with @mcap/core (indexed reader) and prints what it found as JSON:
// every channel's topic, encoding, schema and message count, the time span, the metadata
// names, and how many JSON messages parsed (JavaScript's JSON rejects NaN, so this proves the
// logs are plot-ready). Usage: node read_mcap.mjs FILE
import { McapIndexedReader } from "@mcap/core";
import { decompress } from "fzstd";
import { open } from "node:fs/promises";

const path = process.argv[2];
const handle = await open(path, "r");
const size = BigInt((await handle.stat()).size);
const readable = {
  size: async () => size,
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    await handle.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (data, decompressedSize) => decompress(data, new Uint8Array(Number(decompressedSize))) },
});
const counts = {};
let jsonParsed = 0;
let jsonFailed = 0;
const decoder = new TextDecoder();
for await (const message of reader.readMessages()) {
  const channel = reader.channelsById.get(message.channelId);
  counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
  if (channel.messageEncoding === "json") {
    try { JSON.parse(decoder.decode(message.data)); jsonParsed++; } catch { jsonFailed++; }
  }
}
const channels = {};
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  channels[channel.topic] = { encoding: channel.messageEncoding, schema: schema ? schema.name : "",
    count: counts[channel.topic] ?? 0 };
}
const metadata = [];
for await (const record of reader.readMetadata()) metadata.push(record.name);
await handle.close();
console.log(JSON.stringify({
  channels, jsonParsed, jsonFailed, metadata,
  startNs: reader.statistics ? reader.statistics.messageStartTime.toString() : null,
  endNs: reader.statistics ? reader.statistics.messageEndTime.toString() : null,
}));
