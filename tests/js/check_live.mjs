#!/usr/bin/env node
// Checks armada's live server with Foxglove's own WebSocket client (@foxglove/ws-protocol)
// and decodes every CDR message with @foxglove/omgidl-serialization from the schema the
// server advertised, as Foxglove does.
//
// usage: node [--experimental-websocket] check_live.mjs WS_URL --record RECORD.jsonl --rate HZ
//             [--idl IDL_FILE] [--timeout S]
//
//   Connects to WS_URL, subscribes to every advertised channel, and reads until the status
//   message "demo finished" (sent by armada_live_demo after its last message), then checks:
//     - serverInfo: capability "time"; every CDR channel: encoding cdr, schemaEncoding omgidl,
//       schema = IDL_FILE verbatim; the JSON channels: encoding json, schemaEncoding jsonschema;
//     - each CDR message decodes with MessageReader(schemaName) and equals, field by field, the
//       value the demo recorded for that topic and log time (RECORD.jsonl, one JSON line per
//       published message: {topic, log_time, value});
//     - per channel, the log times received are exactly those a rate limit of HZ in log time
//       forwards from the published ones (first always, then >= last forwarded + 1/HZ);
//       a channel that is not rate-limited (armada/events) receives every message;
//     - armada/live snapshots: t, leader and follower positions equal the recorded
//       LeaderState / EndEffectorState values of the same step;
//     - status messages (info "demo started", a warning, "demo finished"), each also on
//       armada/events as foxglove.Log; Time frames increase and are >= 1/HZ apart.
//   Prints one JSON summary line to stdout; each failure on stderr. Exit 0 ok, 1 failed, 2 usage.
import fs from "node:fs";
import readline from "node:readline";

import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import wsProtocol from "@foxglove/ws-protocol"; // CommonJS: no named exports in ESM

const { FoxgloveClient } = wsProtocol;

function usage(msg) {
  if (msg) console.error(`check_live: ${msg}`);
  console.error("usage: node check_live.mjs WS_URL --record RECORD.jsonl --rate HZ [--idl IDL_FILE] [--timeout S]");
  process.exit(2);
}
const opts = { url: undefined, record: undefined, rate: undefined, idl: undefined, timeout: 60 };
{
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === "--record") opts.record = value();
    else if (a === "--rate") opts.rate = Number(value());
    else if (a === "--idl") opts.idl = value();
    else if (a === "--timeout") opts.timeout = Number(value());
    else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else if (opts.url === undefined) opts.url = a;
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.url || !opts.record || !(opts.rate >= 0)) usage("WS_URL, --record and --rate are required");
}
if (typeof WebSocket === "undefined") {
  console.error("check_live: this node has no global WebSocket (node >= 22, or node 20 with --experimental-websocket)");
  process.exit(2);
}

const failures = [];
const fail = (m) => {
  if (failures.length < 200) console.error(`FAIL ${m}`);
  failures.push(m);
};

// ---- receive ---------------------------------------------------------------------------------
const channels = new Map(); // id -> channel
const bySub = new Map(); // subscription id -> channel
const received = new Map(); // topic -> [{logTime: bigint, bytes: Uint8Array}]
const statuses = [];
const times = [];
let serverInfo;

await new Promise((resolve, reject) => {
  const client = new FoxgloveClient({ ws: new WebSocket(opts.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const timer = setTimeout(() => reject(new Error(`no "demo finished" status within ${opts.timeout} s`)), opts.timeout * 1000);
  client.on("error", (e) => fail(`client error: ${e?.message ?? e}`));
  client.on("serverInfo", (info) => (serverInfo = info));
  client.on("advertise", (list) => {
    for (const ch of list) {
      channels.set(ch.id, ch);
      bySub.set(client.subscribe(ch.id), ch);
      received.set(ch.topic, []);
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const ch = bySub.get(subscriptionId);
    if (!ch) return fail(`message for unknown subscription ${subscriptionId}`);
    received.get(ch.topic).push({ logTime: BigInt(timestamp), bytes: new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice() });
  });
  client.on("time", ({ timestamp }) => times.push(BigInt(timestamp)));
  client.on("status", (s) => {
    statuses.push(s);
    if (s.message === "demo finished") {
      clearTimeout(timer);
      client.close();
      resolve();
    }
  });
  client.on("close", () => {
    clearTimeout(timer);
    resolve();
  });
}).catch((e) => fail(e.message));

// ---- what was published ----------------------------------------------------------------------
const published = new Map(); // topic -> Map(logTime string -> value)
const publishedTimes = new Map(); // topic -> [bigint] in order
for await (const line of readline.createInterface({ input: fs.createReadStream(opts.record) })) {
  if (!line.trim()) continue;
  const r = JSON.parse(line);
  if (!published.has(r.topic)) {
    published.set(r.topic, new Map());
    publishedTimes.set(r.topic, []);
  }
  published.get(r.topic).set(String(r.log_time), r.value);
  publishedTimes.get(r.topic).push(BigInt(r.log_time));
}

const periodNs = opts.rate > 0 ? BigInt(Math.round(1e9 / opts.rate)) : 0n;
function rateLimited(ts) {
  const out = [];
  let last;
  for (const t of ts) {
    if (periodNs === 0n || last === undefined || t < last || t - last >= periodNs) {
      out.push(t);
      last = t;
    }
  }
  return out;
}

// Deep equality of a decoded value with the recorded JSON value (bigint vs number, typed
// arrays vs arrays; doubles compared exactly: the record prints them round-trip).
function same(a, b, path, diffs) {
  if (diffs.length > 3) return;
  if (typeof a === "bigint") {
    if (BigInt(b) !== a) diffs.push(`${path}: ${a} != ${b}`);
  } else if (ArrayBuffer.isView(a) || Array.isArray(a)) {
    const x = Array.from(a);
    if (!Array.isArray(b) || x.length !== b.length) diffs.push(`${path}: length ${x.length} != ${b?.length}`);
    else x.forEach((v, i) => same(v, b[i], `${path}[${i}]`, diffs));
  } else if (a !== null && typeof a === "object") {
    for (const k of Object.keys(b ?? {})) same(a[k], b[k], `${path}.${k}`, diffs);
  } else if (a !== b && !(Number.isNaN(a) && b === null)) {
    diffs.push(`${path}: ${a} != ${b}`);
  }
}

// ---- checks ----------------------------------------------------------------------------------
const idlText = opts.idl ? fs.readFileSync(opts.idl, "utf8") : undefined;
if (!serverInfo) fail("no serverInfo");
else if (!serverInfo.capabilities.includes("time")) fail(`serverInfo.capabilities ${JSON.stringify(serverInfo.capabilities)} lacks "time"`);
if (channels.size === 0) fail("no channel advertised");

const summary = { channels: {}, statuses: statuses.length, times: times.length };
const readers = new Map();
for (const ch of channels.values()) {
  const got = received.get(ch.topic) ?? [];
  const sent = publishedTimes.get(ch.topic);
  const entry = (summary.channels[ch.topic] = { encoding: ch.encoding, received: got.length, published: sent?.length ?? 0 });
  if (ch.encoding === "cdr") {
    if (ch.schemaEncoding !== "omgidl") fail(`${ch.topic}: schemaEncoding ${ch.schemaEncoding}, not omgidl`);
    if (idlText !== undefined && ch.schema !== idlText) fail(`${ch.topic}: the advertised schema is not the IDL file verbatim`);
    let reader = readers.get(ch.schemaName);
    if (!reader) {
      try {
        reader = new MessageReader(ch.schemaName, parseIDL(ch.schema));
      } catch (e) {
        fail(`${ch.topic}: MessageReader("${ch.schemaName}") rejects the advertised schema: ${e.message}`);
        continue;
      }
      readers.set(ch.schemaName, reader);
    }
    if (!sent) {
      fail(`${ch.topic}: advertised but nothing was recorded as published`);
      continue;
    }
    const want = rateLimited(sent);
    entry.expected = want.length;
    if (got.length !== want.length) fail(`${ch.topic}: received ${got.length} messages, the rate limit forwards ${want.length} of ${sent.length}`);
    let decoded = 0, equal = 0;
    got.forEach((m, i) => {
      if (i < want.length && m.logTime !== want[i]) fail(`${ch.topic}: message ${i} has log time ${m.logTime}, expected ${want[i]}`);
      let value;
      try {
        value = reader.readMessage(m.bytes);
        decoded += 1;
      } catch (e) {
        return fail(`${ch.topic}: message ${i} does not decode: ${e.message}`);
      }
      const rec = published.get(ch.topic).get(String(m.logTime));
      if (!rec) return fail(`${ch.topic}: message ${i} (log time ${m.logTime}) was never published`);
      const diffs = [];
      same(value, rec, ch.topic, diffs);
      if (diffs.length) fail(`${ch.topic} @ ${m.logTime}: ${diffs.join("; ")}`);
      else equal += 1;
      if (BigInt(value.header.t_ns) !== m.logTime) fail(`${ch.topic}: header.t_ns ${value.header.t_ns} != log time ${m.logTime}`);
    });
    Object.assign(entry, { decoded, equal });
  } else if (ch.encoding === "json") {
    if (ch.schemaEncoding !== "jsonschema") fail(`${ch.topic}: schemaEncoding ${ch.schemaEncoding}, not jsonschema`);
    try {
      JSON.parse(ch.schema);
    } catch (e) {
      fail(`${ch.topic}: the advertised JSON Schema does not parse: ${e.message}`);
    }
    const msgs = got.map((m) => ({ logTime: m.logTime, value: JSON.parse(new TextDecoder().decode(m.bytes)) }));
    if (ch.topic === "armada/live") {
      const steps = publishedTimes.get("LeaderState") ?? [];
      const want = rateLimited(steps);
      entry.expected = want.length;
      if (msgs.length !== want.length) fail(`armada/live: received ${msgs.length} snapshots, the rate limit forwards ${want.length}`);
      let equal = 0;
      for (const { logTime, value } of msgs) {
        const leader = published.get("LeaderState")?.get(String(logTime));
        if (!leader) {
          fail(`armada/live: snapshot at ${logTime} has no LeaderState of the same step`);
          continue;
        }
        const diffs = [];
        if (BigInt(Math.round(value.t * 1e9)) !== logTime) diffs.push(`t ${value.t} s != log time ${logTime} ns`);
        same(value.leader, leader.x_d, "leader", diffs);
        for (const f of value.followers) {
          const ee = published.get(`EndEffectorState_${f.id}`)?.get(String(logTime));
          if (!ee) diffs.push(`follower ${f.id}: no EndEffectorState_${f.id}`);
          else {
            same(f.x, ee.x, `followers[${f.id}].x`, diffs);
            const e = Math.hypot(ee.x[0] - leader.x_d[0], ee.x[1] - leader.x_d[1]);
            if (Math.abs(f.e_norm - e) > 1e-12) diffs.push(`follower ${f.id}: e_norm ${f.e_norm} != |x - x_d| ${e}`);
          }
        }
        if (diffs.length) fail(`armada/live @ ${logTime}: ${diffs.join("; ")}`);
        else equal += 1;
      }
      entry.equal = equal;
    } else if (ch.topic === "armada/events") {
      if (ch.schemaName !== "foxglove.Log") fail(`armada/events: schemaName ${ch.schemaName}, not foxglove.Log`);
      const logs = msgs.map((m) => m.value);
      entry.messages = logs.map((l) => `${l.level}:${l.message}`);
      // Every status, in order, as foxglove.Log (the demo waits for this client's
      // subscriptions before its first status).
      const wantMsgs = statuses;
      if (logs.length !== wantMsgs.length) fail(`armada/events: ${logs.length} foxglove.Log messages for ${wantMsgs.length} status messages`);
      logs.forEach((l, i) => {
        const s = wantMsgs[i];
        if (!s) return;
        const level = { 0: 2, 1: 3, 2: 4 }[s.level];
        if (l.message !== s.message || l.level !== level) fail(`armada/events[${i}]: ${JSON.stringify(l)} for status ${JSON.stringify(s)}`);
        if (typeof l.timestamp?.sec !== "number" || typeof l.timestamp?.nsec !== "number") fail(`armada/events[${i}]: no timestamp {sec, nsec}`);
      });
    }
  }
}
for (const topic of published.keys())
  if (![...channels.values()].some((c) => c.topic === topic)) fail(`${topic}: published but never advertised`);

const messages = statuses.map((s) => s.message);
if (!messages.includes("demo started")) fail(`status "demo started" missing (${JSON.stringify(messages)})`);
if (!statuses.some((s) => s.level === 1)) fail("no status of level warning (1)");
if (messages[messages.length - 1] !== "demo finished") fail(`the last status is ${JSON.stringify(messages[messages.length - 1])}, not "demo finished"`);
if (times.length === 0) fail("no Time frame");
for (let i = 1; i < times.length; ++i) {
  if (times[i] <= times[i - 1]) fail(`Time frames not increasing: ${times[i - 1]} then ${times[i]}`);
  else if (periodNs && times[i] - times[i - 1] < periodNs) fail(`Time frames ${times[i] - times[i - 1]} ns apart, under 1/rate`);
}

summary.ok = failures.length === 0;
summary.failures = failures.length;
console.log(JSON.stringify(summary));
process.exit(failures.length ? 1 : 0);
