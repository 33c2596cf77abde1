#!/usr/bin/env node
// Opens armada's built-in live page (served by the live server at /) in Debian's headless
// Chromium (puppeteer-core; no browser is downloaded) while a run is going, and checks that it
// updates and stays self-contained.
//
// usage: node check_live_page.mjs PAGE_URL [--followers N] [--screenshot FILE] [--record RECORD.jsonl]
//
//   Chromium: $CHROMIUM, else /usr/bin/chromium; a fresh temporary user-data dir, removed
//   afterwards. Fails when
//     - the console gets an error or a warning, or a script throws;
//     - any request goes anywhere but the page's own origin (HTTP requests are intercepted;
//       WebSockets are seen through the DevTools protocol and must go to the same host:port);
//     - the page does not connect, or shows fewer than N followers;
//     - the simulated time, the snapshot count and some follower's |e| do not change between
//       two readings 1.5 s apart; the two plots stay blank; the event log stays empty;
//     - with --record (what armada_live_demo published, JSON lines {topic, log_time, value}):
//       what each reading shows is not the published state of its time t: the leader's x_d,
//       and per follower x and |e| = |x - x_d| (to the page's display rounding).
//   Prints one summary line to stdout; each failure on stderr. Exit 0 ok, 1 failed, 2 usage.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

import puppeteer from "puppeteer-core";

function usage(msg) {
  if (msg) console.error(`check_live_page: ${msg}`);
  console.error("usage: node check_live_page.mjs PAGE_URL [--followers N] [--screenshot FILE]");
  process.exit(2);
}
let url;
let followers = 1;
let screenshot;
let record;
{
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === "--followers") followers = Number(argv[++i]);
    else if (a === "--screenshot") screenshot = argv[++i];
    else if (a === "--record") record = argv[++i];
    else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else if (url === undefined) url = a;
    else usage(`unexpected argument ${a}`);
  }
  if (!url) usage("no page URL given");
  if (!(followers >= 1)) usage("--followers needs a number >= 1");
}
const origin = new URL(url).origin;
const host = new URL(url).host;
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
if (!fs.existsSync(executablePath)) {
  console.error(`check_live_page: no Chromium at ${executablePath} (set CHROMIUM, or run deploy/install-test-deps.sh)`);
  process.exit(1);
}

// What a reading shows against what was published at its t (the page's rounding: fmt()).
function checkValues(readings) {
  const at = new Map(); // "topic@log_time" -> value
  for (const line of fs.readFileSync(record, "utf8").split("\n")) {
    if (!line) continue;
    const m = JSON.parse(line);
    at.set(`${m.topic}@${m.log_time}`, m.value);
  }
  // fmt(v) of the page: 4 decimals, or 2-digit exponential below 1e-3 / from 1e5.
  const close = (shown, v) => {
    const a = Math.abs(v);
    const tol = a !== 0 && (a < 1e-3 || a >= 1e5) ? a * 0.006 : 0.5e-4 + 1e-12;
    return Math.abs(Number(shown) - v) <= tol;
  };
  for (const r of readings) {
    const logTime = Math.round(Number(r.t) * 1000) * 1_000_000; // t shown to the ms; the demo steps in ms
    const leader = at.get(`LeaderState@${logTime}`);
    if (!leader) {
      fail(`reading at t = ${r.t}: no LeaderState published at ${logTime} ns`);
      continue;
    }
    const xd = leader.x_d;
    const shownLeader = (r.leader.match(/\(([^,]+), ([^)]+)\)/) || []).slice(1);
    if (shownLeader.length !== 2 || !close(shownLeader[0], xd[0]) || !close(shownLeader[1], xd[1]))
      fail(`t = ${r.t}: the page shows the leader at ${r.leader}, published (${xd})`);
    let compared = 0;
    for (const row of r.rows) {
      const id = Number(row.id.slice(9));
      const ee = at.get(`EndEffectorState_${id}@${logTime}`);
      if (!ee) {
        fail(`t = ${r.t}: follower ${id} (row ${row.id}): nothing published at ${logTime} ns`);
        continue;
      }
      ++compared;
      const e = Math.hypot(ee.x[0] - xd[0], ee.x[1] - xd[1]);
      if (!close(row.x1, ee.x[0]) || !close(row.x2, ee.x[1]) || !close(row.e, e))
        fail(`t = ${r.t}: follower ${id} shows x (${row.x1}, ${row.x2}), |e| ${row.e}; published x (${ee.x}), |e| ${e}`);
    }
    if (compared < followers) fail(`t = ${r.t}: ${compared} followers compared with what was published (want ${followers})`);
  }
}

const failures = [];
const fail = (m) => {
  failures.push(m);
  console.error(`FAIL ${m}`);
};
const consoleProblems = [];
const pageErrors = [];
const foreign = [];
const sockets = [];
const blocked = new Set();
const failedRequests = [];
let first, second;

const t0 = Date.now();
const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "armada-chromium-"));
let browser;
try {
  browser = await puppeteer.launch({
    executablePath,
    headless: false, // headless through the flag below, exactly as given
    userDataDir,
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
      "--disable-dev-shm-usage",
      "--no-first-run",
      "--no-default-browser-check",
    ],
    timeout: 60_000,
    protocolTimeout: 120_000,
    handleSIGINT: false,
    handleSIGTERM: false,
    handleSIGHUP: false,
  });
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 900 });
  page.on("console", (m) => {
    const type = m.type();
    if (type === "error" || type === "warn" || type === "warning" || type === "assert")
      consoleProblems.push(`console.${type}: ${m.text()}`);
  });
  page.on("pageerror", (e) => pageErrors.push(`uncaught: ${e?.message ?? String(e)}`));
  page.on("requestfailed", (r) => {
    if (!blocked.has(r.url())) failedRequests.push(`${r.url()}: ${r.failure()?.errorText ?? "failed"}`);
  });
  await page.setRequestInterception(true);
  page.on("request", (r) => {
    const u = r.url();
    let o = "";
    try {
      o = new URL(u).origin;
    } catch {}
    if (o === origin || u.startsWith("data:") || u.startsWith("blob:") || u === "about:blank") r.continue();
    else {
      foreign.push(`${r.resourceType()} ${u}`);
      blocked.add(u);
      r.abort("blockedbyclient");
    }
  });
  const cdp = await page.createCDPSession();
  await cdp.send("Network.enable");
  cdp.on("Network.webSocketCreated", (e) => sockets.push(e.url));
  await page.evaluateOnNewDocument(() => {
    window.addEventListener("unhandledrejection", (e) => console.error(`unhandled rejection: ${e.reason}`));
  });
  const response = await page.goto(url, { waitUntil: "load", timeout: 60_000 });
  if (!response || response.status() !== 200) fail(`loading ${url}: status ${response?.status()}`);
  await page.waitForFunction(() => Number(document.getElementById("samples").textContent) > 0, { timeout: 20_000 }).catch(() => fail("no snapshot shown within 20 s"));

  const read = () =>
    page.evaluate(() => {
      const text = (id) => document.getElementById(id).textContent;
      const rows = [...document.querySelectorAll("#followers tbody tr")].map((r) => ({
        id: r.id,
        e: r.querySelector(".e").textContent,
        x1: r.querySelector(".x1").textContent,
        x2: r.querySelector(".x2").textContent,
      }));
      const inked = (id) => {
        // Read back through a copy made for reading (reading the page's own canvas makes
        // Chromium warn that it was not created with willReadFrequently).
        const c = document.getElementById(id);
        const copy = document.createElement("canvas");
        copy.width = c.width;
        copy.height = c.height;
        const ctx = copy.getContext("2d", { willReadFrequently: true });
        ctx.drawImage(c, 0, 0);
        const d = ctx.getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 3; i < d.length; i += 4) if (d[i] !== 0) n++;
        return n;
      };
      return {
        conn: text("conn-state"),
        server: text("server-name"),
        t: text("sim-time"),
        samples: Number(text("samples")),
        rows,
        leader: text("leader-x"),
        events: [...document.querySelectorAll("#events li")].map((li) => li.textContent),
        inkE: inked("plot-e"),
        inkXY: inked("plot-xy"),
      };
    });
  first = await read();
  await new Promise((r) => setTimeout(r, 1500));
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  second = await read();
  if (screenshot) await page.screenshot({ path: screenshot });

  if (second.conn !== "connected") fail(`connection state "${second.conn}"`);
  if (second.rows.length < followers) fail(`${second.rows.length} follower rows, expected ${followers}`);
  if (second.t === first.t) fail(`simulated time did not change (${first.t})`);
  if (!(second.samples > first.samples)) fail(`snapshot count did not grow (${first.samples} -> ${second.samples})`);
  if (!second.rows.some((r, i) => first.rows[i] && r.e !== first.rows[i].e)) fail("no follower's |e| changed");
  if (second.leader === first.leader) fail(`the leader's position did not change (${first.leader})`);
  if (second.inkE < 500) fail(`the |e| plot is blank (${second.inkE} inked pixels)`);
  if (second.inkXY < 500) fail(`the path plot is blank (${second.inkXY} inked pixels)`);
  if (second.events.length === 0) fail("the event log is empty");
  if (record) checkValues([first, second]);
} catch (e) {
  fail(`Chromium/puppeteer: ${e?.message ?? String(e)}`);
} finally {
  if (browser) {
    const proc = browser.process();
    try {
      let timer;
      await Promise.race([
        browser.close(),
        new Promise((_, rej) => (timer = setTimeout(() => rej(new Error("timeout")), 15_000))),
      ]).finally(() => clearTimeout(timer));
    } catch {
      proc?.kill("SIGKILL");
    }
  }
  for (let i = 0; i < 5; ++i) {
    try {
      fs.rmSync(userDataDir, { recursive: true, force: true });
      break;
    } catch {
      await new Promise((r) => setTimeout(r, 200));
    }
  }
}

for (const m of consoleProblems) fail(m);
for (const m of pageErrors) fail(m);
for (const m of foreign) fail(`request to another origin than ${origin}: ${m}`);
for (const m of failedRequests) fail(`request failed: ${m}`);
if (sockets.length === 0) fail("the page opened no WebSocket");
for (const s of sockets) if (new URL(s).host !== host) fail(`WebSocket to ${s}, not to ${host}`);

const secs = ((Date.now() - t0) / 1000).toFixed(1);
console.log(
  `check_live_page: ${failures.length ? "FAIL" : "OK"} ${JSON.stringify({ first, second, sockets })}; ${consoleProblems.length} console errors/warnings, ${foreign.length + failedRequests.length} foreign/failed requests; ${secs} s`,
);
process.exitCode = failures.length ? 1 : 0;
