#!/usr/bin/env node
// Checks the live view of a real `armada run --live` with Foxglove's own WebSocket client
// (@foxglove/ws-protocol), decoding with @foxglove/omgidl-serialization as Foxglove does, and
// compares what every client received with the run's recording (run.mcap, read with @mcap/core).
//
// usage: node [--experimental-websocket] check_live_run.mjs WS_URL --mcap RUN.mcap --rate HZ
//             [--clients N] [--timeout S]
//
//   Opens N clients (default 8) at once; each subscribes to every advertised channel and reads
//   until the server closes (the logger stops its server after writing its outputs), then:
//     - serverInfo has capability "time"; CDR channels: encoding cdr, schemaEncoding omgidl;
//     - every CDR message decodes with MessageReader(schemaName) (types it can read) and its
//       bytes equal a message of run.mcap on the same topic at the same log time;
//     - stepped topics (one sample per step): the log times received are exactly those a rate
//       limit of HZ in log time forwards from the recorded ones, from the first received on
//       (nothing lost, nothing extra), and there are at least two;
//     - every stepped topic of run.mcap and the armada/live snapshot are advertised;
//     - armada/live snapshots: one entry per follower (EndEffectorState_i of run.mcap), leader
//       and follower positions equal the decoded LeaderState and EndEffectorState_i recorded at
//       the same log time;
//     - status messages came (the run's events), Time frames never go backwards.
//   Prints one JSON summary line to stdout; each failure on stderr. Exit 0 ok, 1 failed, 2 usage.
import fsp from "node:fs/promises";

import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import lz4 from "@foxglove/wasm-lz4";
import zstd from "@foxglove/wasm-zstd";
import wsProtocol from "@foxglove/ws-protocol";
import { McapIndexedReader } from "@mcap/core";

const { FoxgloveClient } = wsProtocol;

function usage(msg) {
  if (msg) console.error(`check_live_run: ${msg}`);
  console.error("usage: node check_live_run.mjs WS_URL --mcap RUN.mcap --rate HZ [--clients N] [--timeout S]");
  process.exit(2);
}
const opts = { url: undefined, mcap: undefined, rate: undefined, clients: 8, timeout: 120 };
{
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === "--mcap") opts.mcap = value();
    else if (a === "--rate") opts.rate = Number(value());
    else if (a === "--clients") opts.clients = Number(value());
    else if (a === "--timeout") opts.timeout = Number(value());
    else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else if (opts.url === undefined) opts.url = a;
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.url || !opts.mcap || !(opts.rate >= 0) || !(opts.clients >= 1)) usage("WS_URL, --mcap and --rate are required");
}
if (typeof WebSocket === "undefined") {
  console.error("check_live_run: this node has no global WebSocket (node >= 22, or node 20 with --experimental-websocket)");
  process.exit(2);
}

const failures = [];
const fail = (m) => {
  if (failures.length < 200) console.error(`FAIL ${m}`);
  failures.push(m);
};
const STEPPED = /^(LeaderState|JointState_\d+|EndEffectorState_\d+|TorqueCommand_\d+|LeaderEstimate_\d+)$/;

// ---- receive, N clients at once --------------------------------------------------------------
function receive(index) {
  const got = { serverInfo: undefined, channels: new Map(), received: new Map(), statuses: [], times: [] };
  return new Promise((resolve) => {
    const bySub = new Map();
    const client = new FoxgloveClient({ ws: new WebSocket(opts.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
    const timer = setTimeout(() => {
      fail(`client ${index}: the server did not close within ${opts.timeout} s`);
      client.close();
      resolve(got);
    }, opts.timeout * 1000);
    client.on("error", (e) => fail(`client ${index}: error ${e?.message ?? e}`));
    client.on("serverInfo", (info) => (got.serverInfo = info));
    client.on("advertise", (list) => {
      for (const ch of list) {
        got.channels.set(ch.id, ch);
        got.received.set(ch.topic, []);
        bySub.set(client.subscribe(ch.id), ch);
      }
    });
    client.on("message", ({ subscriptionId, timestamp, data }) => {
      const ch = bySub.get(subscriptionId);
      if (!ch) return fail(`client ${index}: message for unknown subscription ${subscriptionId}`);
      got.received.get(ch.topic).push({ logTime: BigInt(timestamp), bytes: new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice() });
    });
    client.on("time", ({ timestamp }) => got.times.push(BigInt(timestamp)));
    client.on("status", (s) => got.statuses.push(s));
    client.on("close", () => {
      clearTimeout(timer);
      resolve(got);
    });
  });
}
const clients = await Promise.all(Array.from({ length: opts.clients }, (_, i) => receive(i + 1)));

// ---- the recording ---------------------------------------------------------------------------
await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
  lz4: (buffer, size) => lz4(buffer, Number(size)),
};
const recorded = new Map(); // topic -> Map(logTime string -> [bytes])
const recordedTimes = new Map(); // topic -> [bigint] in log-time order
{
  const handle = await fsp.open(opts.mcap, "r");
  const size = (await handle.stat()).size;
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = Buffer.alloc(Number(length));
      await handle.read(buf, 0, buf.length, Number(offset));
      return new Uint8Array(buf.buffer, buf.byteOffset, buf.length);
    },
  };
  try {
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    for await (const m of reader.readMessages()) {
      const topic = reader.channelsById.get(m.channelId).topic;
      if (!recorded.has(topic)) {
        recorded.set(topic, new Map());
        recordedTimes.set(topic, []);
      }
      const k = String(m.logTime);
      if (!recorded.get(topic).has(k)) recorded.get(topic).set(k, []);
      recorded.get(topic).get(k).push(m.data);
      recordedTimes.get(topic).push(m.logTime);
    }
  } finally {
    await handle.close();
  }
  for (const ts of recordedTimes.values()) ts.sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
}

// ---- checks ----------------------------------------------------------------------------------
const readers = new Map(); // schemaName -> MessageReader | null (cannot read the type)
function readerFor(ch) {
  if (!readers.has(ch.schemaName)) {
    try {
      readers.set(ch.schemaName, new MessageReader(ch.schemaName, parseIDL(ch.schema)));
    } catch {
      readers.set(ch.schemaName, null);
    }
  }
  return readers.get(ch.schemaName);
}
const equalBytes = (a, b) => a.length === b.length && a.every((v, i) => v === b[i]);
const periodNs = opts.rate > 0 ? BigInt(Math.round(1e9 / opts.rate)) : 0n;
function rateLimited(ts) {
  const out = [];
  let last;
  for (const t of ts) {
    if (periodNs === 0n || last === undefined || t - last >= periodNs) {
      out.push(t);
      last = t;
    }
  }
  return out;
}
function decodedAt(topic, logTime) {
  const b = recorded.get(topic)?.get(String(logTime));
  const ch = [...clients[0].channels.values()].find((c) => c.topic === topic);
  const r = ch && readerFor(ch);
  return b && r ? r.readMessage(b[0]) : undefined;
}

// What the server must advertise: every stepped topic of the recording, and the snapshot;
// each snapshot lists every follower (one per EndEffectorState_i recorded).
const steppedRecorded = [...recorded.keys()].filter((t) => STEPPED.test(t)).sort();
const followersRecorded = [...recorded.keys()].filter((t) => /^EndEffectorState_\d+$/.test(t)).length;
if (steppedRecorded.length === 0) fail("run.mcap holds no stepped topic");
if (followersRecorded === 0) fail("run.mcap holds no EndEffectorState_i");
const summary = { clients: opts.clients, topics: {} };
clients.forEach((c, ci) => {
  const who = `client ${ci + 1}`;
  const advertised = new Set([...c.channels.values()].map((ch) => ch.topic));
  const missing = steppedRecorded.filter((t) => !advertised.has(t));
  if (missing.length) fail(`${who}: recorded but never advertised: ${missing.join(", ")}`);
  if (!advertised.has("armada/live")) fail(`${who}: the armada/live snapshot channel was never advertised`);
  if (!c.serverInfo?.capabilities?.includes("time")) fail(`${who}: serverInfo lacks capability "time"`);
  if (c.statuses.length === 0) fail(`${who}: no status message (the run's events)`);
  for (let i = 1; i < c.times.length; ++i) if (c.times[i] < c.times[i - 1]) fail(`${who}: Time frames went backwards`);
  for (const ch of c.channels.values()) {
    const got = c.received.get(ch.topic);
    const s = (summary.topics[ch.topic] ??= { encoding: ch.encoding, received: [], recorded: recordedTimes.get(ch.topic)?.length ?? 0 });
    s.received.push(got.length);
    if (ch.encoding === "cdr") {
      if (ch.schemaEncoding !== "omgidl") fail(`${ch.topic}: schemaEncoding ${ch.schemaEncoding}`);
      const r = readerFor(ch);
      if (!r && STEPPED.test(ch.topic)) fail(`${ch.topic}: MessageReader cannot read ${ch.schemaName}`);
      let unmatched = 0;
      for (const m of got) {
        if (r) {
          try {
            r.readMessage(m.bytes);
          } catch (e) {
            fail(`${who} ${ch.topic} @${m.logTime}: does not decode: ${e.message}`);
          }
        }
        if (!(recorded.get(ch.topic)?.get(String(m.logTime)) ?? []).some((b) => equalBytes(b, m.bytes))) ++unmatched;
      }
      if (unmatched) fail(`${who} ${ch.topic}: ${unmatched} of ${got.length} messages are not in run.mcap at their log time`);
      if (STEPPED.test(ch.topic)) {
        if (got.length < 2) fail(`${who} ${ch.topic}: only ${got.length} messages`);
        else {
          const from = got[0].logTime;
          const want = rateLimited((recordedTimes.get(ch.topic) ?? []).filter((t) => t >= from));
          const have = got.map((m) => m.logTime);
          const same = want.length === have.length && want.every((t, i) => t === have[i]);
          if (!same) fail(`${who} ${ch.topic}: ${have.length} log times received, ${want.length} expected from the recording at ${opts.rate} Hz`);
        }
      }
    } else if (ch.topic === "armada/live") {
      let checked = 0, followersChecked = 0;
      for (const m of got) {
        const snap = JSON.parse(new TextDecoder().decode(m.bytes));
        if (!Array.isArray(snap.followers) || snap.followers.length !== followersRecorded)
          fail(`${who} armada/live @${m.logTime}: ${snap.followers?.length} followers, run.mcap has ${followersRecorded}`);
        const leader = decodedAt("LeaderState", m.logTime);
        if (!leader) continue;
        ++checked;
        const xd = Array.from(leader.x_d);
        if (snap.leader[0] !== xd[0] || snap.leader[1] !== xd[1]) fail(`${who} armada/live @${m.logTime}: leader ${snap.leader} != ${xd}`);
        for (const f of snap.followers ?? []) {
          const ee = decodedAt(`EndEffectorState_${f.id}`, m.logTime);
          if (!ee) continue;
          ++followersChecked;
          const x = Array.from(ee.x);
          if (f.x[0] !== x[0] || f.x[1] !== x[1]) fail(`${who} armada/live @${m.logTime}: follower ${f.id} ${f.x} != ${x}`);
        }
      }
      if (checked < 2) fail(`${who} armada/live: ${checked} snapshots compared with the recording`);
      if (followersChecked < 2 * followersRecorded)
        fail(`${who} armada/live: ${followersChecked} follower positions compared with the recording (want >= ${2 * followersRecorded})`);
    }
  }
});
console.log(JSON.stringify(summary));
process.exit(failures.length ? 1 : 0);
