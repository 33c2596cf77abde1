#!/usr/bin/env node
// Checks an armada run.mcap with the official, independent readers:
//   @mcap/core (McapIndexedReader / McapStreamReader) for the container,
//   @foxglove/omgidl-parser + @foxglove/omgidl-serialization for the OMG IDL schema and
//   the XCDR2 message bytes (what Foxglove itself uses to show such files).
//
// usage: node check_mcap.mjs RUN.mcap [--summary SUMMARY.json] [--truncated]
//                            [--expect EXPECT.json] [--idl IDL_FILE] [--allow-partial] [--xcdr1]
//
//   (default)     the file must be complete: it is opened through its summary/index with
//                 McapIndexedReader and every message of every channel is read; a second,
//                 linear pass with McapStreamReader must reach the footer and see exactly
//                 the same messages (messages outside chunks are not indexed).
//   --truncated   the file may lack its summary and footer (writer killed): it is read
//                 linearly with McapStreamReader, and it may end inside a record. Fails if
//                 no message at all could be read.
//   --summary F   F is the run's summary.json; its `recording: {file, topics: [{topic,
//                 sender_id, received, recorded, gaps}]}` must match the file: for every
//                 (topic, sender_id) the MCAP holds exactly `recorded` messages, and no
//                 (topic, sender_id) is in the file that is not listed.
//   --expect F    F is a JSON object {topic: count} of exact message counts.
//   --idl F       every schema's data must be the bytes of F (the project's IDL) verbatim.
//   --allow-partial  a type with a sequence/array of non-primitive elements (XCDR2 puts a
//                 DHEADER before it, which @foxglove/omgidl-serialization 1.0.3 does not
//                 read) is a failure, since Foxglove cannot decode it; with this flag it is a
//                 warning, and such messages are decoded up to that member (header included).
//   --xcdr1       the run had dds.representation: xcdr1: every message must be plain XCDR1
//                 (CDR_LE/CDR_BE, no DHEADER), which the same readers decode with the same
//                 (@appendable) schema: in XCDR1 an appendable struct is encoded as a final
//                 one, and no member needs a DHEADER, so every type decodes completely and
//                 re-encodes (MessageWriter, CDR_LE) byte for byte.
//
// Prints one JSON object (per-topic counts, senders, steps, gaps; totals; attachments and
// metadata) to stdout. Exit status 0 when every check passed, 1 otherwise (each failure is
// also printed to stderr, one line each), 2 on a usage error.
import fs from "node:fs";
import fsp from "node:fs/promises";
import path from "node:path";

import { CdrReader, EncapsulationKind } from "@foxglove/cdr";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";
import lz4 from "@foxglove/wasm-lz4";
import zstd from "@foxglove/wasm-zstd";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";

// ---- command line --------------------------------------------------------------------------
function usage(msg) {
  if (msg) console.error(`check_mcap: ${msg}`);
  console.error(
    "usage: node check_mcap.mjs RUN.mcap [--summary SUMMARY.json] [--truncated] [--expect EXPECT.json] [--idl IDL_FILE] [--allow-partial] [--xcdr1]",
  );
  process.exit(2);
}
const opts = { file: undefined, summary: undefined, truncated: false, expect: undefined, idl: undefined, allowPartial: false, xcdr1: false };
{
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === "--summary") opts.summary = value();
    else if (a === "--expect") opts.expect = value();
    else if (a === "--idl") opts.idl = value();
    else if (a === "--truncated") opts.truncated = true;
    else if (a === "--allow-partial") opts.allowPartial = true;
    else if (a === "--xcdr1") opts.xcdr1 = true;
    else if (a === "-h" || a === "--help") usage();
    else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else if (opts.file === undefined) opts.file = a;
    else usage(`unexpected argument ${a}`);
  }
  if (opts.file === undefined) usage("no MCAP file given");
}

// ---- failures ------------------------------------------------------------------------------
const failures = [];
const warnings = [];
function fail(msg) {
  failures.push(msg);
  console.error(`FAIL ${msg}`);
}
function warn(msg) {
  warnings.push(msg);
  console.error(`warning: ${msg}`);
}
// Per-message failures are many when something is wrong: print the first few of each kind.
const messageFailureCounts = new Map();
function messageFail(kind, msg) {
  const n = (messageFailureCounts.get(kind) ?? 0) + 1;
  messageFailureCounts.set(kind, n);
  if (n <= 5) fail(msg);
}

// ---- decompression (the handlers @mcap/core asks for; MCAP lz4 is the LZ4 frame format) ----
await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (buffer, decompressedSize) => zstd.decompress(buffer, Number(decompressedSize)),
  lz4: (buffer, decompressedSize) => lz4(buffer, Number(decompressedSize)),
};

// ---- schemas -------------------------------------------------------------------------------
const expectedIdl = opts.idl ? fs.readFileSync(opts.idl) : undefined;
const textDecoder = new TextDecoder("utf-8", { fatal: true });

// Topics whose every sender publishes every step (gaps are counted only for these).
const STEPPED = /^(LeaderState|JointState_\d+|EndEffectorState_\d+|TorqueCommand_\d+)$/;

// What @foxglove/omgidl-serialization 1.0.3 cannot read in XCDR2: a sequence or array whose
// element type is not primitive (struct, string, enum) carries a DHEADER in XCDR2 (DDS-XTypes
// 1.3, 7.4.3.5.3; Cyclone DDS writes it), and MessageReader does not read that DHEADER.
// Returns the dotted path of the first such member, or undefined.
function unsupportedMember(defsByName, def, prefix = "", depth = 0) {
  if (depth > 16 || !def || def.aggregatedKind !== "struct") return undefined;
  for (const f of def.definitions) {
    if (f.isConstant === true) continue;
    const where = prefix + f.name;
    if (f.isArray === true && (f.isComplex === true || f.type === "string" || f.enumType !== undefined))
      return where;
    if (f.isComplex === true) {
      const inner = unsupportedMember(defsByName, defsByName.get(f.type), where + ".", depth + 1);
      if (inner) return inner;
    }
  }
  return undefined;
}
// Whether MessageWriter (which writes PLAIN_CDR2 without any DHEADER) reproduces the body of
// this type byte for byte: only primitive, string and primitive-sequence members, and nested
// structs that are @final (no DHEADER of their own).
function reEncodable(defsByName, def, depth = 0) {
  if (depth > 16 || !def || def.aggregatedKind !== "struct") return false;
  for (const f of def.definitions) {
    if (f.isConstant === true || f.isComplex !== true) continue;
    if (f.isArray === true) return false;
    const inner = defsByName.get(f.type);
    if (!inner || !(inner.annotations && "final" in inner.annotations)) return false;
    if (!reEncodable(defsByName, inner, depth + 1)) return false;
  }
  return true;
}

const schemaCache = new Map(); // schema id -> {ok, error?, reader, writer?, partial?, appendable}
function prepareSchema(schema) {
  const cached = schemaCache.get(schema.id);
  if (cached) return cached;
  const s = { ok: false, name: schema.name };
  schemaCache.set(schema.id, s);
  if (schema.encoding !== "omgidl") {
    s.error = `schema ${schema.id} (${schema.name}) has encoding "${schema.encoding}", expected "omgidl"`;
    return s;
  }
  if (expectedIdl && Buffer.compare(Buffer.from(schema.data), expectedIdl) !== 0)
    fail(`schema ${schema.id} (${schema.name}): data is not ${opts.idl} verbatim (${schema.data.byteLength} vs ${expectedIdl.length} bytes)`);
  let text;
  try {
    text = textDecoder.decode(schema.data);
  } catch (e) {
    s.error = `schema ${schema.id} (${schema.name}): data is not UTF-8: ${e.message}`;
    return s;
  }
  let defs;
  try {
    defs = parseIDL(text);
  } catch (e) {
    s.error = `schema ${schema.id} (${schema.name}): @foxglove/omgidl-parser cannot parse it: ${e.message}`;
    return s;
  }
  const defsByName = new Map(defs.map((d) => [d.name, d]));
  const root = defsByName.get(schema.name);
  if (!root || root.aggregatedKind !== "struct") {
    s.error = `schema ${schema.id}: the IDL defines no struct named "${schema.name}" (schema.name must be the fully scoped type name, e.g. armada::JointState)`;
    return s;
  }
  s.appendable = !!(root.annotations && "appendable" in root.annotations);
  // XCDR1 has no DHEADERs at all: nothing the reader cannot read, everything re-encodable.
  s.unsupported = opts.xcdr1 ? undefined : unsupportedMember(defsByName, root);
  try {
    if (s.unsupported === undefined) {
      s.reader = new MessageReader(schema.name, defs);
      if (opts.xcdr1 || reEncodable(defsByName, root)) s.writer = new MessageWriter(schema.name, defs, {});
    } else {
      // Decode, still with the official reader, the members before the first one it cannot
      // read (the header comes first in every armada type), and report the rest as not decoded.
      const top = s.unsupported.split(".")[0];
      const cut = root.definitions.findIndex((f) => f.name === top);
      const prefixRoot = { ...root, definitions: root.definitions.slice(0, cut) };
      s.reader = new MessageReader(schema.name, defs.map((d) => (d === root ? prefixRoot : d)));
      s.partial = true;
      (opts.allowPartial ? warn : fail)(
        `${schema.name}: @foxglove/omgidl-serialization cannot decode member "${s.unsupported}" (a sequence/array of non-primitive elements, which XCDR2 prefixes with a DHEADER that its MessageReader does not read), so Foxglove cannot show this type; only the members before it are decoded here`,
      );
    }
  } catch (e) {
    s.error = `schema ${schema.id} (${schema.name}): MessageReader rejects it: ${e.message}`;
    return s;
  }
  s.ok = true;
  return s;
}

// ---- per-topic statistics ------------------------------------------------------------------
const topics = new Map(); // topic -> stats
const runIds = new Set();
let totalMessages = 0;
let decodedMessages = 0;
let partiallyDecoded = 0;
const channelErrorsReported = new Set();

function topicStats(topic) {
  let t = topics.get(topic);
  if (!t) {
    t = {
      messages: 0,
      schema: undefined,
      encapsulation: {},
      senders: new Map(), // sender -> count
      steps: new Map(), // sender -> number[]
      decoded: 0,
      partially_decoded: 0,
      re_encoded_identical: 0,
      channel_ids: new Set(),
    };
    topics.set(topic, t);
  }
  return t;
}

const KIND_NAMES = Object.fromEntries(
  Object.entries(EncapsulationKind)
    .filter(([, v]) => typeof v === "number")
    .map(([k, v]) => [v, k]),
);
const DELIMITED = new Set([
  EncapsulationKind.RTPS_DELIMITED_CDR2_LE,
  EncapsulationKind.RTPS_DELIMITED_CDR2_BE,
  EncapsulationKind.DELIMITED_CDR2_LE,
  EncapsulationKind.DELIMITED_CDR2_BE,
]);
const hex = (n, w = 2) => "0x" + n.toString(16).padStart(w, "0");

function isUint(v) {
  return typeof v === "bigint" ? v >= 0n : Number.isInteger(v) && v >= 0;
}

// One message: framing of the XCDR2 bytes, decode with the official reader, header fields,
// and (where the writer can reproduce the type) a byte-exact re-encoding of the decoded value.
function consume(channel, schema, message) {
  ++totalMessages;
  const t = topicStats(channel.topic);
  ++t.messages;
  t.channel_ids.add(channel.id);
  const where = `${channel.topic} (channel ${channel.id}, log_time ${message.logTime})`;
  if (channel.messageEncoding !== "cdr") {
    if (!channelErrorsReported.has(channel.id)) {
      channelErrorsReported.add(channel.id);
      fail(`${channel.topic}: channel ${channel.id} has message encoding "${channel.messageEncoding}", expected "cdr"`);
    }
    return;
  }
  if (!schema) {
    if (!channelErrorsReported.has(channel.id)) {
      channelErrorsReported.add(channel.id);
      fail(`${channel.topic}: channel ${channel.id} refers to schema ${channel.schemaId}, which the file does not define`);
    }
    return;
  }
  const s = prepareSchema(schema);
  t.schema = schema.name;
  if (!s.ok) {
    if (!channelErrorsReported.has(channel.id)) {
      channelErrorsReported.add(channel.id);
      fail(`${channel.topic}: ${s.error}`);
    }
    return;
  }
  const data = message.data;
  if (data.byteLength < 8) {
    messageFail(`short:${channel.topic}`, `${where}: ${data.byteLength} bytes, too short for encapsulation header + DHEADER`);
    return;
  }
  if (opts.xcdr1) {
    consumeXcdr1(channel, schema, s, t, where, data);
    return;
  }
  // Encapsulation header: {0x00, kind} then 2 option bytes whose low 2 bits count the
  // padding bytes at the end (DDS-XTypes 1.3, 7.6.3.1.2). CdrReader parses the same header.
  const kind = data[1];
  const kindName = KIND_NAMES[kind] ?? hex(kind);
  t.encapsulation[kindName] = (t.encapsulation[kindName] ?? 0) + 1;
  let cdr;
  try {
    cdr = new CdrReader(data);
  } catch (e) {
    messageFail(`encap:${channel.topic}`, `${where}: unreadable encapsulation header: ${e.message}`);
    return;
  }
  if (data[0] !== 0 || !cdr.isCDR2 || !DELIMITED.has(cdr.kind)) {
    messageFail(
      `encap:${channel.topic}`,
      `${where}: encapsulation ${hex(data[0])} ${hex(kind)} (${kindName}) is not XCDR2 delimited CDR (D_CDR2_LE = 0x00 0x09), as Cyclone DDS writes @appendable types`,
    );
    return;
  }
  if (!s.appendable)
    messageFail(`final:${channel.topic}`, `${where}: delimited CDR2 but ${schema.name} is not @appendable in the schema`);
  const dheader = cdr.dHeader();
  const padding = data[3] & 3;
  if (8 + dheader + padding !== data.byteLength) {
    messageFail(
      `frame:${channel.topic}`,
      `${where}: ${data.byteLength} bytes, but encapsulation (4) + DHEADER (4) + ${dheader} + padding ${padding} (option bits) = ${8 + dheader + padding}`,
    );
    return;
  }
  let msg;
  try {
    msg = s.reader.readMessage(data);
  } catch (e) {
    messageFail(`decode:${channel.topic}`, `${where}: MessageReader("${schema.name}") cannot decode it: ${e.message}`);
    return;
  }
  const h = msg?.header;
  if (
    !h ||
    typeof h !== "object" ||
    !isUint(h.run_id) ||
    !isUint(h.sender_id) ||
    !isUint(h.step) ||
    !(typeof h.t_ns === "bigint" || Number.isInteger(h.t_ns))
  ) {
    messageFail(
      `header:${channel.topic}`,
      `${where}: decoded message has no complete header {run_id, sender_id, step, t_ns}: ${JSON.stringify(h, (k, v) => (typeof v === "bigint" ? v.toString() : v))}`,
    );
    return;
  }
  if (s.writer) {
    // PLAIN_CDR2 of the decoded value must be exactly the DHEADER's bytes: the schema
    // accounts for every byte, nothing was skipped or misaligned.
    const le = cdr.kind === EncapsulationKind.RTPS_DELIMITED_CDR2_LE || cdr.kind === EncapsulationKind.DELIMITED_CDR2_LE;
    s.writer.cdrOptions = { kind: le ? EncapsulationKind.RTPS_CDR2_LE : EncapsulationKind.RTPS_CDR2_BE };
    let again;
    try {
      again = s.writer.writeMessage(msg).subarray(4);
    } catch (e) {
      messageFail(`reencode:${channel.topic}`, `${where}: MessageWriter cannot re-encode the decoded value: ${e.message}`);
      return;
    }
    const body = data.subarray(8, 8 + dheader);
    if (again.byteLength !== body.byteLength || Buffer.compare(Buffer.from(again), Buffer.from(body)) !== 0) {
      messageFail(
        `reencode:${channel.topic}`,
        `${where}: the decoded value does not account for the bytes: re-encoded ${again.byteLength} bytes, DHEADER says ${dheader}${again.byteLength === body.byteLength ? " (same length, different bytes)" : ""}`,
      );
      return;
    }
    ++t.re_encoded_identical;
  }
  if (s.partial) {
    ++partiallyDecoded;
    ++t.partially_decoded;
  } else {
    ++decodedMessages;
    ++t.decoded;
  }
  runIds.add(h.run_id.toString());
  const sender = Number(h.sender_id);
  t.senders.set(sender, (t.senders.get(sender) ?? 0) + 1);
  let steps = t.steps.get(sender);
  if (!steps) t.steps.set(sender, (steps = []));
  steps.push(Number(h.step));
}

// --xcdr1: plain XCDR1 (CDR_LE, CDR_BE), decoded and re-encoded whole with the same readers.
function consumeXcdr1(channel, schema, s, t, where, data) {
  const kind = data[1];
  const kindName = KIND_NAMES[kind] ?? hex(kind);
  t.encapsulation[kindName] = (t.encapsulation[kindName] ?? 0) + 1;
  let cdr;
  try {
    cdr = new CdrReader(data);
  } catch (e) {
    messageFail(`encap:${channel.topic}`, `${where}: unreadable encapsulation header: ${e.message}`);
    return;
  }
  const le = cdr.kind === EncapsulationKind.CDR_LE;
  if (data[0] !== 0 || cdr.isCDR2 || !(le || cdr.kind === EncapsulationKind.CDR_BE)) {
    messageFail(
      `encap:${channel.topic}`,
      `${where}: encapsulation ${hex(data[0])} ${hex(kind)} (${kindName}) is not plain XCDR1 (CDR_LE = 0x00 0x01), as dds.representation: xcdr1 writes`,
    );
    return;
  }
  let msg;
  try {
    msg = s.reader.readMessage(data);
  } catch (e) {
    messageFail(`decode:${channel.topic}`, `${where}: MessageReader("${schema.name}") cannot decode it: ${e.message}`);
    return;
  }
  const h = msg?.header;
  if (!h || typeof h !== "object" || !isUint(h.run_id) || !isUint(h.sender_id) || !isUint(h.step) ||
      !(typeof h.t_ns === "bigint" || Number.isInteger(h.t_ns))) {
    messageFail(`header:${channel.topic}`, `${where}: decoded message has no complete header {run_id, sender_id, step, t_ns}`);
    return;
  }
  // The decoded value accounts for every byte: XCDR1 of it is the payload (before the padding
  // the option bits count).
  s.writer.cdrOptions = { kind: le ? EncapsulationKind.CDR_LE : EncapsulationKind.CDR_BE };
  let again;
  try {
    again = s.writer.writeMessage(msg).subarray(4);
  } catch (e) {
    messageFail(`reencode:${channel.topic}`, `${where}: MessageWriter cannot re-encode the decoded value: ${e.message}`);
    return;
  }
  const body = data.subarray(4, data.byteLength - (data[3] & 3));
  if (Buffer.compare(Buffer.from(again), Buffer.from(body)) !== 0) {
    messageFail(`reencode:${channel.topic}`, `${where}: the decoded value does not account for the bytes: re-encoded ${again.byteLength}, payload ${body.byteLength}`);
    return;
  }
  ++t.re_encoded_identical;
  ++decodedMessages;
  ++t.decoded;
  runIds.add(h.run_id.toString());
  const sender = Number(h.sender_id);
  t.senders.set(sender, (t.senders.get(sender) ?? 0) + 1);
  let steps = t.steps.get(sender);
  if (!steps) t.steps.set(sender, (steps = []));
  steps.push(Number(h.step));
}

// ---- readers -------------------------------------------------------------------------------
// IReadable over a file handle (what McapIndexedReader needs: size() and read(offset, length)).
function fileReadable(handle, size) {
  return {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const n = Number(length);
      const buf = Buffer.alloc(n);
      let done = 0;
      while (done < n) {
        const { bytesRead } = await handle.read(buf, done, n - done, Number(offset) + done);
        if (bytesRead === 0) throw new Error(`read past the end of ${opts.file} at ${Number(offset) + done}`);
        done += bytesRead;
      }
      return new Uint8Array(buf.buffer, buf.byteOffset, n);
    },
  };
}

// Linear pass with McapStreamReader. onMessage(channel, schema, message) when given.
// Returns {messages, complete, bytesUnparsed, perChannel, attachments, metadata, header}.
async function streamPass(onMessage) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  const schemas = new Map();
  const channels = new Map();
  const perChannel = new Map();
  const attachments = [];
  const metadata = [];
  let header;
  let messages = 0;
  let bytes = 0;
  for await (const piece of fs.createReadStream(opts.file, { highWaterMark: 1 << 20 })) {
    bytes += piece.byteLength;
    reader.append(new Uint8Array(piece.buffer, piece.byteOffset, piece.byteLength));
    for (let r; (r = reader.nextRecord()); ) {
      switch (r.type) {
        case "Header":
          header = r;
          break;
        case "Schema":
          schemas.set(r.id, r);
          break;
        case "Channel":
          channels.set(r.id, r);
          break;
        case "Message": {
          ++messages;
          perChannel.set(r.channelId, (perChannel.get(r.channelId) ?? 0) + 1);
          const ch = channels.get(r.channelId);
          if (onMessage) onMessage(ch, ch.schemaId === 0 ? undefined : schemas.get(ch.schemaId), r);
          break;
        }
        case "Attachment":
          attachments.push({ name: r.name, media_type: r.mediaType, bytes: r.data.byteLength });
          break;
        case "Metadata":
          metadata.push({ name: r.name, keys: [...r.metadata.keys()] });
          break;
        default:
          break;
      }
    }
    if (reader.done()) break;
  }
  return {
    header,
    messages,
    complete: reader.done(),
    bytes,
    bytesUnparsed: reader.done() ? 0 : reader.bytesRemaining(),
    perChannel,
    channels,
    attachments,
    metadata,
  };
}

const out = { file: opts.file, mode: opts.truncated ? "truncated" : "indexed" };
const counts = new Map(); // topic -> Map(sender -> count), for --summary

try {
  const size = (await fsp.stat(opts.file)).size;
  out.bytes = size;
  if (!opts.truncated) {
    const handle = await fsp.open(opts.file, "r");
    try {
      const reader = await McapIndexedReader.Initialize({ readable: fileReadable(handle, size), decompressHandlers });
      out.library = reader.header.library;
      out.profile = reader.header.profile;
      const compression = {};
      for (const c of reader.chunkIndexes) compression[c.compression || "none"] = (compression[c.compression || "none"] ?? 0) + 1;
      out.chunks = { count: reader.chunkIndexes.length, compression };
      const perChannel = new Map();
      for await (const m of reader.readMessages()) {
        const ch = reader.channelsById.get(m.channelId);
        perChannel.set(m.channelId, (perChannel.get(m.channelId) ?? 0) + 1);
        consume(ch, ch.schemaId === 0 ? undefined : reader.schemasById.get(ch.schemaId), m);
      }
      if (reader.statistics) {
        const st = reader.statistics;
        if (st.messageCount !== BigInt(totalMessages))
          fail(`Statistics record says ${st.messageCount} messages, the index gives ${totalMessages}`);
        for (const [id, n] of st.channelMessageCounts) {
          const got = perChannel.get(id) ?? 0;
          if (n !== BigInt(got))
            fail(`Statistics record says ${n} messages on channel ${id} (${reader.channelsById.get(id)?.topic}), the index gives ${got}`);
        }
        if (st.channelCount !== reader.channelsById.size)
          fail(`Statistics record says ${st.channelCount} channels, the summary has ${reader.channelsById.size}`);
      } else {
        warn("the file has no Statistics record");
      }
      out.attachments = [];
      for await (const a of reader.readAttachments()) // reads each record, checks its CRC
        out.attachments.push({ name: a.name, media_type: a.mediaType, bytes: a.data.byteLength });
      if (out.attachments.length !== reader.attachmentIndexes.length)
        fail(`${reader.attachmentIndexes.length} attachment indexes but ${out.attachments.length} attachments read`);
      out.metadata = [];
      for await (const md of reader.readMetadata()) out.metadata.push({ name: md.name, keys: [...md.metadata.keys()] });
      if (out.metadata.length !== reader.metadataIndexes.length)
        fail(`${reader.metadataIndexes.length} metadata indexes but ${out.metadata.length} metadata records read`);
      // Independent second look: the data section read linearly must hold the same messages.
      const lin = await streamPass(undefined);
      out.stream_pass = { messages: lin.messages, complete: lin.complete };
      if (!lin.complete) fail(`McapStreamReader did not reach a valid Footer and closing magic (${lin.bytesUnparsed} bytes left unparsed)`);
      if (lin.messages !== totalMessages)
        fail(`the data section holds ${lin.messages} messages but only ${totalMessages} are reachable through the chunk indexes (messages outside chunks, or chunks missing from the index?)`);
      for (const [id, n] of lin.perChannel)
        if ((perChannel.get(id) ?? 0) !== n)
          fail(`channel ${id} (${lin.channels.get(id)?.topic}): ${n} messages in the data section, ${perChannel.get(id) ?? 0} through the index`);
      if (lin.attachments.length !== out.attachments.length || lin.metadata.length !== out.metadata.length)
        fail(`the data section has ${lin.attachments.length} attachments / ${lin.metadata.length} metadata, the summary indexes ${out.attachments.length} / ${out.metadata.length}`);
    } finally {
      await handle.close();
    }
  } else {
    const lin = await streamPass(consume);
    out.library = lin.header?.library;
    out.profile = lin.header?.profile;
    out.complete = lin.complete;
    out.bytes_unparsed = lin.bytesUnparsed; // the record the writer was writing when killed
    out.attachments = lin.attachments;
    out.metadata = lin.metadata;
    if (!lin.header) fail("no Header record could be read");
    if (totalMessages === 0) fail(`no message could be read from the truncated file (${lin.bytes} bytes, ${lin.bytesUnparsed} unparsed)`);
  }
} catch (e) {
  fail(`${opts.truncated ? "McapStreamReader" : "McapIndexedReader"} on ${opts.file}: ${e.message}`);
}

// ---- per-topic output ----------------------------------------------------------------------
out.topics = {};
for (const [topic, t] of [...topics].sort(([a], [b]) => a.localeCompare(b))) {
  const senders = {};
  const gaps = {};
  const duplicates = {};
  let first;
  let last;
  const stepped = STEPPED.test(topic);
  const perSender = new Map();
  for (const [sender, steps] of [...t.steps].sort(([a], [b]) => a - b)) {
    senders[sender] = t.senders.get(sender);
    perSender.set(sender, t.senders.get(sender));
    const sorted = [...steps].sort((a, b) => a - b);
    const unique = sorted.filter((v, i) => i === 0 || v !== sorted[i - 1]);
    if (first === undefined || sorted[0] < first) first = sorted[0];
    if (last === undefined || sorted[sorted.length - 1] > last) last = sorted[sorted.length - 1];
    // Missing steps between consecutive samples of this sender (order-independent).
    gaps[sender] = unique[unique.length - 1] - unique[0] + 1 - unique.length;
    if (sorted.length !== unique.length) duplicates[sender] = sorted.length - unique.length;
  }
  counts.set(topic, perSender);
  out.topics[topic] = {
    schema: t.schema,
    messages: t.messages,
    decoded: t.decoded,
    ...(t.partially_decoded ? { partially_decoded: t.partially_decoded } : {}),
    re_encoded_identical: t.re_encoded_identical,
    encapsulation: t.encapsulation,
    senders,
    first_step: first ?? null,
    last_step: last ?? null,
    step_gaps: stepped ? gaps : null,
    ...(Object.keys(duplicates).length ? { duplicate_steps: duplicates } : {}),
  };
  if (t.channel_ids.size > 1) warn(`topic ${topic} is on ${t.channel_ids.size} channels (${[...t.channel_ids].join(", ")})`);
}
out.totals = {
  messages: totalMessages,
  decoded: decodedMessages,
  partially_decoded: partiallyDecoded,
  topics: topics.size,
  run_ids: [...runIds],
};
if (runIds.size > 1) fail(`messages of ${runIds.size} different runs in one file: run_id ${[...runIds].join(", ")}`);
for (const [kind, n] of messageFailureCounts) if (n > 5) console.error(`     ... and ${n - 5} more (${kind})`);

// ---- --summary -----------------------------------------------------------------------------
if (opts.summary) {
  let summary;
  try {
    summary = JSON.parse(fs.readFileSync(opts.summary, "utf8"));
  } catch (e) {
    fail(`cannot read ${opts.summary}: ${e.message}`);
  }
  const rec = summary?.recording;
  if (summary && (!rec || !Array.isArray(rec.topics))) {
    fail(`${opts.summary} has no "recording": {file, topics: [...]} section`);
  } else if (rec) {
    const result = { checked: 0, file: rec.file };
    if (typeof rec.file !== "string" || path.basename(rec.file) !== path.basename(opts.file))
      fail(`${opts.summary}: recording.file is ${JSON.stringify(rec.file)}, the checked file is ${path.basename(opts.file)}`);
    const listed = new Set();
    let sum = 0;
    for (const e of rec.topics) {
      const key = `${e.topic}/${e.sender_id}`;
      if (typeof e.topic !== "string" || !Number.isInteger(e.sender_id) || !Number.isInteger(e.recorded)) {
        fail(`${opts.summary}: recording.topics entry ${JSON.stringify(e)} lacks topic/sender_id/recorded`);
        continue;
      }
      if (listed.has(key)) fail(`${opts.summary}: ${e.topic} sender ${e.sender_id} is listed twice`);
      listed.add(key);
      sum += e.recorded;
      ++result.checked;
      const got = counts.get(e.topic)?.get(e.sender_id) ?? 0;
      if (got !== e.recorded)
        fail(`topic ${e.topic}, sender ${e.sender_id}: summary.json says recorded = ${e.recorded}, the MCAP holds ${got} (decoded) messages`);
      if (Number.isInteger(e.received) && e.recorded > e.received)
        fail(`topic ${e.topic}, sender ${e.sender_id}: summary.json says recorded ${e.recorded} > received ${e.received}`);
      const mine = out.topics[e.topic]?.step_gaps?.[e.sender_id];
      if (Number.isInteger(e.gaps) && mine !== undefined && mine !== e.gaps)
        warn(`topic ${e.topic}, sender ${e.sender_id}: summary.json says gaps = ${e.gaps}, the MCAP's steps have ${mine} missing`);
    }
    for (const [topic, perSender] of counts)
      for (const [sender, n] of perSender)
        if (!listed.has(`${topic}/${sender}`)) fail(`topic ${topic}, sender ${sender}: ${n} messages in the MCAP, not listed in summary.json recording.topics`);
    if (sum !== totalMessages) fail(`summary.json recorded counts sum to ${sum}, the MCAP holds ${totalMessages} messages`);
    result.recorded_sum = sum;
    out.summary_check = result;
  }
}

// ---- --expect ------------------------------------------------------------------------------
if (opts.expect) {
  let expect;
  try {
    expect = JSON.parse(fs.readFileSync(opts.expect, "utf8"));
  } catch (e) {
    fail(`cannot read ${opts.expect}: ${e.message}`);
  }
  if (expect) {
    for (const [topic, n] of Object.entries(expect)) {
      const got = out.topics[topic]?.messages ?? 0;
      if (got !== n) fail(`topic ${topic}: expected ${n} messages, the MCAP holds ${got}`);
    }
    out.expect_check = { checked: Object.keys(expect).length };
  }
}

out.warnings = warnings;
out.failures = failures;
out.ok = failures.length === 0;
process.stdout.write(JSON.stringify(out, null, 2) + "\n");
process.exitCode = out.ok ? 0 : 1;
