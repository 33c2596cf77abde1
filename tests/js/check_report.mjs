#!/usr/bin/env node
// Opens an armada report.html in Debian's headless Chromium (driven by puppeteer-core; no
// browser is downloaded) and checks that it renders cleanly and is self-contained.
//
// usage: node check_report.mjs REPORT.html [--min-svg N]
//
//   Chromium: $CHROMIUM, else /usr/bin/chromium; a fresh temporary user-data dir, removed
//   afterwards. The page is loaded from file://; it fails when
//     - the console gets an error or a warning,
//     - a script throws (uncaught exception / unhandled rejection),
//     - any request other than the report file itself is made (data:/blob: URLs are inline
//       and allowed; everything else is blocked and reported: the report must be
//       self-contained), or a request fails,
//     - fewer than N (default 1) outermost <svg> elements are present, or one of them has an
//       empty bounding box (width or height 0).
//   Prints one summary line to stdout; each failure on stderr. Exit 0 ok, 1 failed, 2 usage.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { pathToFileURL } from "node:url";

import puppeteer from "puppeteer-core";

function usage(msg) {
  if (msg) console.error(`check_report: ${msg}`);
  console.error("usage: node check_report.mjs REPORT.html [--min-svg N]");
  process.exit(2);
}
let file;
let minSvg = 1;
{
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === "--min-svg") {
      const v = argv[++i];
      if (v === undefined || !/^\d+$/.test(v)) usage("--min-svg needs a whole number");
      minSvg = Number(v);
    } else if (a === "-h" || a === "--help") usage();
    else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else if (file === undefined) file = a;
    else usage(`unexpected argument ${a}`);
  }
  if (file === undefined) usage("no report given");
}
const abs = path.resolve(file);
if (!fs.existsSync(abs)) {
  console.error(`check_report: ${abs} does not exist`);
  process.exit(1);
}
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
if (!fs.existsSync(executablePath)) {
  console.error(`check_report: no Chromium at ${executablePath} (set CHROMIUM, or run deploy/install-test-deps.sh)`);
  process.exit(1);
}
const url = pathToFileURL(abs).href;

const failures = [];
function fail(msg) {
  failures.push(msg);
  console.error(`FAIL ${msg}`);
}
const consoleProblems = [];
const pageErrors = [];
const foreignRequests = [];
const blocked = new Set(); // URLs this script aborted (their "requestfailed" is not news)
const failedRequests = [];

const t0 = Date.now();
const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "armada-chromium-"));
let browser;
let svgInfo = { total: 0, outer: [] };
try {
  browser = await puppeteer.launch({
    executablePath,
    // Headless through the flag below, exactly as given (puppeteer adds no headless flag of
    // its own with headless: false).
    headless: false,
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
    if (type === "error" || type === "warn" || type === "warning" || type === "assert") {
      const loc = m.location();
      consoleProblems.push(`console.${type}: ${m.text()}${loc?.url ? ` (${loc.url}:${loc.lineNumber ?? "?"})` : ""}`);
    }
  });
  page.on("pageerror", (e) => pageErrors.push(`uncaught: ${e?.message ?? String(e)}`));
  page.on("requestfailed", (r) => {
    if (!blocked.has(r.url())) failedRequests.push(`${r.url()}: ${r.failure()?.errorText ?? "failed"}`);
  });
  await page.setRequestInterception(true);
  page.on("request", (r) => {
    const u = r.url();
    if (u === url || u.startsWith("data:") || u.startsWith("blob:") || u === "about:blank") {
      r.continue();
    } else {
      foreignRequests.push(`${r.resourceType()} ${u}`);
      blocked.add(u);
      r.abort("blockedbyclient");
    }
  });
  // Unhandled promise rejections do not reach "pageerror" in every Chromium version.
  await page.evaluateOnNewDocument(() => {
    window.addEventListener("unhandledrejection", (e) => console.error(`unhandled rejection: ${e.reason}`));
  });
  const response = await page.goto(url, { waitUntil: ["load", "networkidle0"], timeout: 60_000 });
  if (response && !response.ok() && response.status() !== 0) fail(`loading ${url}: status ${response.status()}`);
  // Let scripts that draw on load finish their layout.
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  svgInfo = await page.evaluate(() => {
    const all = [...document.querySelectorAll("svg")];
    const outer = all
      .filter((s) => !s.ownerSVGElement)
      .map((s, i) => {
        const r = s.getBoundingClientRect();
        const name = s.id || s.getAttribute("aria-label") || s.closest("[id]")?.id || `#${i + 1}`;
        return { name, width: r.width, height: r.height };
      });
    return { total: all.length, outer, title: document.title, readyState: document.readyState };
  });
  if (svgInfo.readyState !== "complete") fail(`document.readyState is ${svgInfo.readyState} after load`);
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
      await new Promise((r) => setTimeout(r, 200)); // Chromium may still be writing
    }
  }
}

for (const m of consoleProblems) fail(m);
for (const m of pageErrors) fail(m);
for (const m of foreignRequests) fail(`request besides the report itself (not self-contained): ${m}`);
for (const m of failedRequests) fail(`request failed: ${m}`);
const empty = svgInfo.outer.filter((s) => !(s.width > 0 && s.height > 0));
for (const s of empty) fail(`<svg> ${s.name} has an empty bounding box (${s.width} x ${s.height})`);
if (svgInfo.outer.length < minSvg) fail(`${svgInfo.outer.length} <svg> elements, expected at least ${minSvg}`);

const secs = ((Date.now() - t0) / 1000).toFixed(1);
const line =
  `${path.basename(abs)}: ${svgInfo.outer.length} svg (${svgInfo.outer.length - empty.length} with a non-empty box, min ${minSvg}), ` +
  `${consoleProblems.length} console errors/warnings, ${pageErrors.length} page errors, ` +
  `${foreignRequests.length + failedRequests.length} foreign/failed requests; ${secs} s`;
console.log(`check_report: ${failures.length ? "FAIL" : "OK"} ${line}`);
process.exitCode = failures.length ? 1 : 0;
