#!/usr/bin/env node
// Makes fixtures for the reader checks' self-test, without any armada binary:
//
// usage: node make_fixture.mjs OUT_DIR IDL_FILE
//
//   run.mcap            a complete, chunked, indexed MCAP in the layout the logger promises:
//                       schemas "armada::<Type>" (encoding omgidl, data = IDL_FILE verbatim),
//                       channels with message encoding cdr, messages = XCDR2 delimited CDR
//                       (D_CDR2_LE, 00 09) as Cyclone DDS puts @appendable types on the wire.
//                       JointState_1/_2 and LeaderState for steps 0..K and one ServiceEvent,
//                       written by @foxglove/omgidl-serialization's MessageWriter (PLAIN_CDR2
//                       body, wrapped in the DHEADER and padded as Cyclone does: checked against
//                       bytes captured from Cyclone DDS 0.10.2). Chunks alternate zstd /
//                       uncompressed; attachments scenario.yaml and armada.idl, metadata armada.run.
//   summary.json        {recording: {file, topics: [{topic, sender_id, received, recorded, gaps}]}}
//   expect.json         {topic: count}
//   summary-bad.json    like summary.json with JointState_2's count off by one (must fail)
//   expect-bad.json     like expect.json with LeaderState off by one (must fail)
//   truncated.mcap      run.mcap cut inside a chunk before the summary (writer killed)
//   bad-message.mcap    like run.mcap, but three JointState_1 messages are broken (must fail)
//   xcdr1.mcap          one JointState_1 message in XCDR1 (CDR_LE, no DHEADER) (must fail)
//   cyclone.mcap        JointState, ServiceEvent and a NeighbourList with a sequence of structs, as
//                       Cyclone DDS 0.10.2 sent them, with the IDL they were captured with
//                       (CAPTURE_IDL below) as schema
//   report-ok.html      self-contained page with 6 inline SVGs (must pass --min-svg 5)
//   report-console-error.html   calls console.error (must fail)
//   report-external.html        loads an external image (must fail: not self-contained)
//   report-empty-svg.html       6 SVGs, one of them with a zero-size box (must fail)
//   report-page-error.html      throws an uncaught exception (must fail)
import fs from "node:fs";
import path from "node:path";

import { EncapsulationKind } from "@foxglove/cdr";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageWriter } from "@foxglove/omgidl-serialization";
import zstd from "@foxglove/wasm-zstd";
import { McapWriter } from "@mcap/core";

const [outDir, idlFile] = process.argv.slice(2);
if (!outDir || !idlFile) {
  console.error("usage: node make_fixture.mjs OUT_DIR IDL_FILE");
  process.exit(2);
}
fs.mkdirSync(outDir, { recursive: true });
await zstd.isLoaded;

const idlBytes = fs.readFileSync(idlFile);
const defs = parseIDL(idlBytes.toString("utf8"));
const RUN_ID = 0x0123456789abcdefn;
const STEP_NS = 1_000_000n;
const K = 300; // steps 0..K
const N = 2; // followers

// PLAIN_CDR2 body from MessageWriter, then what Cyclone sends for an @appendable type:
// encapsulation {00 09, options}, DHEADER = body length, body, padding to 4 bytes whose count
// is in the low 2 bits of the options (DDS-XTypes 1.3, 7.6.3.1.2).
function xcdr2(type, value, definitions = defs) {
  const body = new MessageWriter(type, definitions, { kind: EncapsulationKind.RTPS_CDR2_LE }).writeMessage(value).subarray(4);
  const pad = (4 - (body.byteLength % 4)) % 4;
  const out = new Uint8Array(8 + body.byteLength + pad);
  out.set([0x00, EncapsulationKind.RTPS_DELIMITED_CDR2_LE, 0x00, pad], 0);
  new DataView(out.buffer).setUint32(4, body.byteLength, true);
  out.set(body, 8);
  return out;
}
// XCDR1 for the negative fixture: plain CDR_LE, no DHEADER.
function xcdr1(type, value) {
  return new MessageWriter(type, defs, { kind: EncapsulationKind.CDR_LE }).writeMessage(value);
}
function header(sender, step) {
  return { run_id: RUN_ID, sender_id: sender, step: BigInt(step), t_ns: BigInt(step) * STEP_NS };
}

// ---- bytes captured from Cyclone DDS 0.10.2 (dds_takecdr + ddsi_serdata_to_ser) ------------
// They belong to the IDL below (the project's types as they were when captured, including the
// former NeighbourList with a sequence of structs), so they stay valid whatever idl/armada.idl
// becomes; they go into cyclone.mcap with this IDL as schema.
const CAPTURE_IDL = `module armada {
  const unsigned long MAX_VECTOR = 64;
  const unsigned long MAX_NEIGHBOURS = 64;
  const unsigned long MAX_EVENT_TEXT = 256;
  typedef sequence<double, MAX_VECTOR> Vector;
  @final @nested
  struct SampleHeader {
    unsigned long long run_id;
    unsigned long sender_id;
    unsigned long long step;
    long long t_ns;
  };
  @appendable
  struct JointState {
    SampleHeader header;
    @key unsigned long id;
    Vector q;
    Vector q_dot;
    boolean diverged;
  };
  @final @nested
  struct NeighbourWeight {
    unsigned long id;
    double weight;
  };
  @appendable
  struct NeighbourList {
    SampleHeader header;
    @key unsigned long id;
    sequence<NeighbourWeight, MAX_NEIGHBOURS> neighbours;
    double leader_weight;
    unsigned long topology_version;
    unsigned long long from_step;
    unsigned long version_count;
  };
  enum ServiceEventKind { EVENT_INFO, EVENT_WARNING, EVENT_ERROR, EVENT_STARTED };
  @appendable
  struct ServiceEvent {
    SampleHeader header;
    @key unsigned long id;
    ServiceEventKind kind;
    string<MAX_EVENT_TEXT> text;
    unsigned long related_id;
    double value;
  };
};
`;
const CAPTURED = [
  {
    type: "JointState",
    hex: "0009000349000000050000000000000001000000090000000000000040548900000000000100000002000000333333333333d33f9a9999999999c93f020000000000000000000000000000000000000001000000",
    value: { header: { run_id: 5n, sender_id: 1, step: 9n, t_ns: 9000000n }, id: 1, q: [0.3, 0.2], q_dot: [0, 0], diverged: true },
  },
  {
    type: "ServiceEvent",
    hex: "000900003c0000000500000000000000e903000003000000000000000000000000000000e9030000030000000600000068656c6c6f00000002000000000000000000d03f",
    value: { header: { run_id: 5n, sender_id: 1001, step: 3n, t_ns: 0n }, id: 1001, kind: 3, text: "hello", related_id: 2, value: 0.25 },
  },
  {
    // MessageWriter cannot write this one (the sequence of structs needs a DHEADER).
    type: "NeighbourList",
    hex: "00090000580000008877665544332211e80300000700000000000000c0cf6a0000000000010000001c0000000200000002000000000000000000e03f03000000000000000000f83f000000000000f03f01000000000000000000000001000000",
  },
];
// The wrapping above must give exactly what Cyclone sent.
{
  const captureDefs = parseIDL(CAPTURE_IDL);
  for (const c of CAPTURED.filter((c) => c.value)) {
    const mine = Buffer.from(xcdr2(`armada::${c.type}`, c.value, captureDefs)).toString("hex");
    if (mine !== c.hex) {
      console.error(`make_fixture: MessageWriter + DHEADER gives for ${c.type}\n  ${mine}\nbut Cyclone DDS sent\n  ${c.hex}`);
      process.exit(1);
    }
  }
}

class FileWritable {
  constructor(file) {
    this.fd = fs.openSync(file, "w");
    this.pos = 0n;
  }
  async write(buffer) {
    fs.writeSync(this.fd, buffer);
    this.pos += BigInt(buffer.byteLength);
  }
  position() {
    return this.pos;
  }
  close() {
    fs.closeSync(this.fd);
  }
}

// Writes one MCAP; mutate(topic, step, bytes) may replace a message's bytes.
async function writeMcap(file, { mutate, onlyTopic } = {}) {
  const wr = new FileWritable(file);
  let chunkNo = 0;
  const mcap = new McapWriter({
    writable: wr,
    chunkSize: 4096,
    compressChunk: (data) =>
      chunkNo++ % 2 === 0 ? { compression: "zstd", compressedData: zstd.compress(data, 3) } : { compression: "", compressedData: data },
  });
  await mcap.start({ profile: "", library: "armada make_fixture.mjs" });
  await mcap.addMetadata({
    name: "armada.run",
    metadata: new Map([
      ["run_id", RUN_ID.toString()],
      ["step_ns", STEP_NS.toString()],
      ["followers", String(N)],
    ]),
  });
  await mcap.addAttachment({
    name: "scenario.yaml",
    mediaType: "application/yaml",
    logTime: 0n,
    createTime: 0n,
    data: new TextEncoder().encode("name: fixture\n"),
  });
  await mcap.addAttachment({ name: "armada.idl", mediaType: "text/plain", logTime: 0n, createTime: 0n, data: idlBytes });
  const schemaIds = new Map();
  const channel = async (topic, type) => {
    const name = `armada::${type}`;
    if (!schemaIds.has(name)) schemaIds.set(name, await mcap.registerSchema({ name, encoding: "omgidl", data: idlBytes }));
    return mcap.registerChannel({
      topic,
      schemaId: schemaIds.get(name),
      messageEncoding: "cdr",
      metadata: new Map([["dds_type", name]]),
    });
  };
  const counts = new Map(); // `${topic}/${sender}` -> n
  const seq = new Map();
  const add = async (ch, topic, sender, step, bytes) => {
    if (onlyTopic && topic !== onlyTopic) return;
    if (mutate) bytes = mutate(topic, step, bytes);
    const key = `${topic}/${sender}`;
    counts.set(key, (counts.get(key) ?? 0) + 1);
    const s = seq.get(ch) ?? 0;
    seq.set(ch, s + 1);
    const t = BigInt(step) * STEP_NS;
    await mcap.addMessage({ channelId: ch, sequence: s, logTime: t, publishTime: t, data: bytes });
  };
  const leader = await channel("LeaderState", "LeaderState");
  const joints = [];
  for (let i = 1; i <= N; ++i) joints.push(await channel(`JointState_${i}`, "JointState"));
  const events = await channel("ServiceEvent", "ServiceEvent");
  await add(events, "ServiceEvent", 1001, 3,
    xcdr2("armada::ServiceEvent", { header: header(1001, 3), id: 1001, kind: 3, text: "logger started", related_id: 0, value: 0 }));
  for (let k = 0; k <= K; ++k) {
    const t = k * 1e-3;
    await add(leader, "LeaderState", 0, k,
      xcdr2("armada::LeaderState", { header: header(0, k), x_d: [1.0, 2.5 + t], xd_dot: [0, 1], xd_ddot: [0, 0] }));
    for (let i = 1; i <= N; ++i)
      await add(joints[i - 1], `JointState_${i}`, i, k,
        xcdr2("armada::JointState", {
          header: header(i, k),
          id: i,
          q: [0.3 + t, 0.2 - t],
          q_dot: [1, -1],
          diverged: k === K && i === 2,
        }));
  }
  await mcap.end();
  wr.close();
  return counts;
}

const counts = await writeMcap(path.join(outDir, "run.mcap"));
const topics = [...counts].map(([key, n]) => {
  const [topic, sender] = key.split("/");
  return { topic, sender_id: Number(sender), received: n, recorded: n, gaps: 0 };
});
const summary = { run: { mode: "fixture" }, recording: { file: "run.mcap", topics } };
fs.writeFileSync(path.join(outDir, "summary.json"), JSON.stringify(summary, null, 2) + "\n");
const expect = { LeaderState: K + 1, ServiceEvent: 1 };
for (let i = 1; i <= N; ++i) expect[`JointState_${i}`] = K + 1;
fs.writeFileSync(path.join(outDir, "expect.json"), JSON.stringify(expect, null, 2) + "\n");
const bad = structuredClone(summary);
bad.recording.topics.find((e) => e.topic === "JointState_2").recorded += 1;
fs.writeFileSync(path.join(outDir, "summary-bad.json"), JSON.stringify(bad, null, 2) + "\n");
fs.writeFileSync(path.join(outDir, "expect-bad.json"), JSON.stringify({ ...expect, LeaderState: K }, null, 2) + "\n");

// Cut inside the data section (the summary, DataEnd and footer are gone, the last record is
// incomplete), as a SIGKILLed writer leaves it.
const full = fs.readFileSync(path.join(outDir, "run.mcap"));
fs.writeFileSync(path.join(outDir, "truncated.mcap"), full.subarray(0, Math.floor(full.length * 0.55)));

// Three broken JointState_1 messages: cut short (framing), a sequence length far beyond the
// data (the reader must throw), and 4 bytes the schema does not account for inside the DHEADER.
function corrupt(topic, step, bytes) {
  if (topic !== "JointState_1" || step < 100 || step > 102) return bytes;
  if (step === 100) return bytes.subarray(0, bytes.byteLength - 12);
  const b = Uint8Array.from(bytes);
  const v = new DataView(b.buffer);
  if (step === 101) {
    v.setUint32(8 + 28 + 4, 1000, true); // q's length (after the 28-byte header and the id)
    return b;
  }
  const dheader = v.getUint32(4, true);
  const body = b.subarray(8, 8 + dheader);
  const out = new Uint8Array(8 + dheader + 4 + ((4 - ((dheader + 4) % 4)) % 4));
  out.set(b.subarray(0, 8));
  out.set(body, 8);
  new DataView(out.buffer).setUint32(4, dheader + 4, true);
  out[3] = out.byteLength - 8 - (dheader + 4);
  return out;
}
await writeMcap(path.join(outDir, "bad-message.mcap"), { mutate: corrupt });
await writeMcap(path.join(outDir, "xcdr1.mcap"), {
  mutate: (topic, step, bytes) =>
    topic === "JointState_1" && step === 5
      ? xcdr1("armada::JointState", { header: header(1, 5), id: 1, q: [0.3, 0.2], q_dot: [1, -1], diverged: false })
      : bytes,
});

// Cyclone's own bytes, with CAPTURE_IDL as schema; uncompressed chunks.
{
  const wr = new FileWritable(path.join(outDir, "cyclone.mcap"));
  const mcap = new McapWriter({ writable: wr });
  await mcap.start({ profile: "", library: "armada make_fixture.mjs" });
  const idl = new TextEncoder().encode(CAPTURE_IDL);
  for (const [i, c] of CAPTURED.entries()) {
    const schemaId = await mcap.registerSchema({ name: `armada::${c.type}`, encoding: "omgidl", data: idl });
    const channelId = await mcap.registerChannel({ topic: c.type, schemaId, messageEncoding: "cdr", metadata: new Map() });
    const data = Uint8Array.from(Buffer.from(c.hex, "hex"));
    new DataView(data.buffer).setBigUint64(8, 5n, true); // one run_id for all (header.run_id comes first)
    await mcap.addMessage({ channelId, sequence: 0, logTime: BigInt(i), publishTime: BigInt(i), data });
  }
  await mcap.end();
  wr.close();
}

// ---- HTML ----------------------------------------------------------------------------------
const svg = (i, w = 120, h = 80) =>
  `<svg xmlns="http://www.w3.org/2000/svg" width="${w}" height="${h}" viewBox="0 0 120 80" role="img" aria-label="plot ${i}">` +
  `<polyline fill="none" stroke="#1f77b4" points="0,70 30,40 60,50 90,10 120,20"/></svg>`;
const page = (body, head = "") =>
  `<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>fixture report</title>` +
  `<style>body{font-family:sans-serif} figure{display:inline-block}</style>${head}</head>\n<body><h1>Run report (fixture)</h1>\n${body}\n</body></html>\n`;
const six = Array.from({ length: 6 }, (_, i) => `<figure>${svg(i + 1)}<figcaption>plot ${i + 1}</figcaption></figure>`).join("\n");
const html = {
  "report-ok.html": page(six),
  "report-console-error.html": page(six + `\n<script>console.error("plot data missing");</script>`),
  "report-external.html": page(six + `\n<img alt="logo" src="http://127.0.0.1:9/logo.png">`),
  "report-empty-svg.html": page(six.replace(svg(6), svg(6, 0, 0))),
  "report-page-error.html": page(six + `\n<script>undefinedFunction();</script>`),
};
for (const [name, text] of Object.entries(html)) fs.writeFileSync(path.join(outDir, name), text);

console.log(
  JSON.stringify({ dir: outDir, messages: [...counts.values()].reduce((a, b) => a + b, 0), truncated_bytes: Math.floor(full.length * 0.55), full_bytes: full.length }),
);
