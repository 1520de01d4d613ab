// The web ground station end to end, as a pilot uses it: `sepiida fly --sim` and
// `sepiida gcs serve` on loopback, the page in headless Chromium. Sees live depth and pitch
// update, sets a parameter and sees an out-of-bounds one refused, checks, predicts and
// uploads a mission, starts it, aborts it, sees the abort in the feed and the vehicle
// surfacing, downloads the log (and resumes a cut download) and views it. A screenshot of
// each step goes to target/e2e-screenshots/. Fails with a message naming the step.
//
//   cargo build -p sepiida && (cd crates/sepiida-gcs-web/e2e && npm ci && node e2e.mjs)
import fs from "node:fs";
import path from "node:path";
import { launchBrowser, root, scratch, startStack, stop, field } from "./lib.mjs";

const LIMIT_MS = 170000; // the whole test, well under three minutes
const shots = scratch("e2e-screenshots");
const work = scratch("e2e-work");
const started = Date.now();
const hardStop = setTimeout(() => { console.error(`e2e: over ${LIMIT_MS / 1000} s, giving up`); process.exit(1); }, LIMIT_MS);

const MISSION = `[mission]
name = "e2e-sine"
description = "hold level, then a ±15° pitch sine"
time_limit_s = 150

[[step]]
kind = "hold_pitch"
pitch_deg = 0.0
duration_s = 5.0
controller = "pid"

[[step]]
kind = "pitch_sine"
amplitude_deg = 15.0
period_s = 30.0
cycles = 4
controller = "pid"
`;

let step = "start";
const results = [];
function pass(what, detail) {
  const s = ((Date.now() - started) / 1000).toFixed(1);
  results.push(`ok ${results.length + 1} - ${what}${detail ? ` (${detail})` : ""} [${s} s]`);
  console.log(results[results.length - 1]);
}

let stack, browser;
async function main() {
  stack = await startStack(work, { depthM: 3, durationS: 170 });
  pass("vehicle and station started", `vehicle ${stack.fly.value}, ${stack.url}`);
  browser = await launchBrowser();
  const context = await browser.newContext({ viewport: { width: 1366, height: 900 }, acceptDownloads: true });
  const page = await context.newPage();
  const consoleErrors = [];
  // HTTP errors the test causes on purpose (the refused parameter: 422) are logged by the
  // browser as "Failed to load resource"; script errors are what must not happen.
  page.on("console", (m) => { if (m.type() === "error" && !m.text().startsWith("Failed to load resource")) consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  // The signing key stays in the station: every HTTP body and WebSocket frame the page gets
  // is searched for it (as the hex text of the key file and as base64 of its bytes).
  const keyHex = fs.readFileSync(stack.key, "utf8").trim().toLowerCase();
  const keyForms = [keyHex, Buffer.from(keyHex, "hex").toString("base64")];
  let seenBytes = 0, sawParams = false;
  const leaks = [];
  const search = (where, text) => {
    seenBytes += text.length;
    if (text.includes("PIT_KP")) sawParams = true; // the search sees what the page sees
    if (keyForms.some((k) => text.toLowerCase().includes(k.toLowerCase()))) leaks.push(where);
  };
  page.on("response", async (r) => { try { search(r.url(), (await r.body()).toString("latin1")); } catch (_) { /* a redirect or a download has no body here */ } });
  page.on("websocket", (ws) => ws.on("framereceived", (f) => search(ws.url(), String(f.payload))));
  const shot = (name) => page.screenshot({ path: path.join(shots, `${name}.png`), fullPage: false });

  step = "load the page";
  await page.goto(stack.url, { waitUntil: "load" });
  const nav = await page.evaluate(() => {
    const n = performance.getEntriesByType("navigation")[0];
    return { domContentLoadedMs: n.domContentLoadedEventEnd, loadMs: n.loadEventEnd, transferBytes: n.transferSize };
  });
  pass("page loaded", `DOMContentLoaded ${nav.domContentLoadedMs.toFixed(0)} ms, load ${nav.loadMs.toFixed(0)} ms`);

  step = "live depth and pitch update";
  await page.waitForFunction(() => window.sepiidaStats().rows > 20 && window.sepiidaStats().depthPoints > 3, null, { timeout: 20000 });
  const a = await page.evaluate(() => window.sepiidaStats());
  await page.waitForTimeout(1500);
  const b = await page.evaluate(() => window.sepiidaStats());
  if (!(b.rows > a.rows && b.depthPoints > a.depthPoints)) throw new Error(`no new rows: ${JSON.stringify(a)} then ${JSON.stringify(b)}`);
  const plotted = await page.evaluate(() => [plots.depth.data[2].filter((v) => v !== null).length, plots.pitch.data[2].filter((v) => v !== null).length]);
  if (!(plotted[0] > 3 && plotted[1] > 20)) throw new Error(`plots hold ${plotted} depth/pitch points`);
  await page.waitForFunction(() => document.getElementById("mode").dataset.mode === "IDLE", null, { timeout: 10000 });
  await shot("01-live");
  pass("live depth and pitch update", `${a.rows} → ${b.rows} rows, plotted ${plotted[0]} depth and ${plotted[1]} pitch points`);

  step = "set a parameter";
  await page.click('#tabs button[data-tab="params"]');
  const kp = page.locator('#param-table input[name="PIT_KP"]');
  await kp.waitFor({ timeout: 15000 });
  const kpRow = page.locator('#param-table tr:has(input[name="PIT_KP"])');
  await kp.fill("0.35");
  await kpRow.locator("button").click();
  await page.waitForFunction(() => /set to 0\.35/.test(document.querySelector('#param-table tr:has(input[name="PIT_KP"]) td.result').textContent), null, { timeout: 10000 });
  pass("PIT_KP set to 0.35");

  step = "an out-of-bounds parameter is refused";
  await kp.fill("9");
  await kp.press("Enter");
  await page.waitForFunction(() => /refused/.test(document.querySelector('#param-table tr:has(input[name="PIT_KP"]) td.result').textContent), null, { timeout: 10000 });
  const refusal = await kpRow.locator("td.result").textContent();
  if (!/is not allowed: \[0, 2\]/.test(refusal) || !/stays 0\.35/.test(refusal)) throw new Error(`the refusal does not give the bounds and the kept value: ${refusal}`);
  if ((await kp.inputValue()) !== "0.35") throw new Error("the field does not show the kept value");
  await kpRow.scrollIntoViewIfNeeded();
  await shot("02-params-refused");
  pass("PIT_KP = 9 refused next to the field", refusal.trim());

  step = "mission check as you type";
  await page.click('#tabs button[data-tab="mission"]');
  await page.fill("#editor", MISSION.replace("amplitude_deg = 15.0", "amplitude_deg = 95.0"));
  await page.waitForFunction(() => document.getElementById("check").className === "err", null, { timeout: 10000 });
  const err = await page.textContent("#check");
  const line = MISSION.split("\n").findIndex((l) => l.startsWith("amplitude_deg")) + 1;
  if (!err.includes(`line ${line}:`) || !/amplitude_deg/.test(err)) throw new Error(`the check does not point at line ${line}'s amplitude_deg: ${err}`);
  await shot("03-mission-invalid");
  pass("an invalid mission is flagged at its line", err.trim());
  await page.fill("#editor", MISSION);
  await page.waitForFunction(() => document.getElementById("check").className === "ok", null, { timeout: 10000 });
  pass("the fixed mission checks", (await page.textContent("#check")).trim());

  step = "predict";
  await page.click("#m-predict");
  await page.waitForFunction(() => /complete/.test(document.getElementById("predict-summary").textContent), null, { timeout: 30000 });
  const summary = (await page.textContent("#predict-summary")).trim();
  const predPoints = await page.evaluate(() => plots.pDepth.data[0].length);
  if (predPoints < 100) throw new Error(`the prediction plot has ${predPoints} points`);
  await shot("04-predicted");
  pass("prediction", summary);

  step = "upload";
  await page.click("#m-upload");
  await page.waitForFunction(() => /loaded/.test(document.getElementById("toast").textContent), null, { timeout: 20000 });
  pass("uploaded", (await page.textContent("#toast")).trim());
  await page.click("#m-vehicle");
  await page.waitForSelector("#confirm-dialog[open]");
  await page.click("#confirm-no");
  const onVehicle = await page.textContent("#vehicle-mission");
  if (onVehicle !== MISSION) throw new Error("the vehicle's mission is not what was uploaded");
  await shot("05-uploaded");
  pass("the vehicle's mission, downloaded, is the one uploaded");

  step = "start";
  await page.click('#tabs button[data-tab="live"]');
  await page.click("#start");
  await page.waitForSelector("#confirm-dialog[open]");
  await page.click("#confirm-yes");
  await page.waitForFunction(() => document.getElementById("mode").dataset.mode === "MISSION", null, { timeout: 10000 });
  await page.waitForTimeout(9000); // into the sine, so the trace and the overlay show it
  const overlay = await page.textContent("#overlay-note");
  if (!/prediction/.test(overlay)) throw new Error("no prediction overlay during the mission");
  const predOnLive = await page.evaluate(() => plots.pitch.data[1].filter((v) => v !== null).length);
  if (predOnLive < 10) throw new Error(`the live pitch plot has ${predOnLive} predicted points`);
  // Where the vehicle is going: the prediction runs ahead of the newest live row.
  const ahead = await page.evaluate(() => {
    const d = plots.pitch.data, lastLive = live.t[live.t.length - 1];
    let lastPred = -Infinity;
    d[0].forEach((x, i) => { if (d[1][i] !== null) lastPred = x; });
    return lastPred - lastLive;
  });
  if (!(ahead > 10)) throw new Error(`the prediction is only ${ahead} s ahead of the live trace`);
  await shot("06-mission-running");
  pass("mission running, prediction over the live trace", `${predOnLive} predicted pitch points in view, ${ahead.toFixed(0)} s ahead of now`);

  step = "abort";
  const depthBefore = await page.evaluate(() => state.depth_m);
  const t0 = Date.now();
  await page.click("#abort");
  await page.waitForSelector("#abort-dialog[open]");
  await shot("07-abort-confirm");
  await page.click("#abort-yes");
  await page.waitForSelector("#feed-list li.abort", { timeout: 10000 });
  const abortMs = Date.now() - t0;
  const abortText = await page.textContent("#feed-list li.abort");
  if (!/ABORT/.test(abortText)) throw new Error(`the highlighted feed entry is not the abort: ${abortText}`);
  await page.waitForFunction(() => ["ABORT", "SURFACED"].includes(document.getElementById("mode").dataset.mode), null, { timeout: 5000 });
  await shot("08-aborted");
  pass("abort in the feed, highlighted", `${abortText.trim()}; two clicks to the vehicle's text in ${abortMs} ms`);

  step = "the vehicle is surfacing";
  // Rising: the abort's recovery (full buoyancy, mass aft) at work.
  await page.waitForFunction((d0) => state.mode === "ABORT" && state.depth_m < d0 - 0.3, depthBefore, { timeout: 30000 });
  pass("the vehicle is rising", `depth ${depthBefore} m → ${await page.evaluate(() => state.depth_m)} m`);

  step = "download the log";
  await page.click('#tabs button[data-tab="logs"]');
  const row = page.locator("#log-table tbody tr").first();
  await row.waitFor({ timeout: 15000 });
  const logName = (await row.locator("td").first().textContent()).trim();
  await row.locator("button", { hasText: "Download" }).click();
  await page.waitForFunction(() => /downloaded/.test(document.querySelector("#log-table tbody tr td:nth-child(3)").textContent), null, { timeout: 30000 });
  const shoreFile = path.join(work, "shore-logs", logName);
  const full = fs.statSync(shoreFile).size;
  pass("log downloaded to the shore", `${logName}, ${full} bytes`);

  step = "resume a cut download";
  fs.truncateSync(shoreFile, Math.floor(full / 2));
  await page.click("#log-refresh");
  await page.locator("#log-table tbody tr button", { hasText: "Resume download" }).first().click();
  await page.waitForFunction(() => /downloaded/.test(document.querySelector("#log-table tbody tr td:nth-child(3)").textContent), null, { timeout: 30000 });
  const resumed = fs.statSync(shoreFile).size;
  if (resumed < full) throw new Error(`the resumed log is ${resumed} bytes, shorter than the first ${full}`);
  pass("cut download resumed", `${Math.floor(full / 2)} → ${resumed} bytes`);

  step = "view and save the log";
  await page.locator("#log-table tbody tr button", { hasText: "View" }).first().click();
  await page.waitForFunction(() => /cycle records/.test(document.getElementById("viewer-note").textContent), null, { timeout: 20000 });
  const viewerNote = (await page.textContent("#viewer-note")).trim();
  const events = await page.textContent("#viewer-events");
  if (!/Abort/.test(events)) throw new Error(`the viewer's events do not show the abort: ${events.slice(0, 300)}`);
  const [download] = await Promise.all([page.waitForEvent("download"), page.locator("#log-table tbody tr a").first().click()]);
  const saved = path.join(work, "saved.mcap");
  await download.saveAs(saved);
  const head = fs.readFileSync(saved).subarray(0, 5);
  if (head.toString("latin1") !== "\x89MCAP") throw new Error("the saved file is not an MCAP file");
  await page.locator("#viewer-title").scrollIntoViewIfNeeded();
  await shot("09-log-viewer");
  pass("log viewed and saved", `${viewerNote}; saved ${fs.statSync(saved).size} bytes`);

  step = "the vehicle surfaces";
  await page.waitForFunction(() => document.getElementById("mode").dataset.mode === "SURFACED", null, { timeout: 60000 });
  const depthAfter = await page.evaluate(() => state.depth_m);
  await page.click('#tabs button[data-tab="live"]');
  await page.waitForTimeout(500);
  // After the abort the prediction stops where the mission ended, not where it would have gone.
  const past = await page.evaluate(() => {
    const d = plots.depth.data;
    let lastPred = -Infinity;
    d[0].forEach((x, i) => { if (d[1][i] !== null) lastPred = x; });
    return { lastPred, end: state.mission_end_t_s, note: document.getElementById("overlay-note").textContent };
  });
  if (past.end === null || past.lastPred > past.end + 0.5 || !/ended/.test(past.note)) throw new Error(`after the abort the prediction is drawn on: ${JSON.stringify(past)}`);
  await shot("10-surfaced");
  pass("the vehicle surfaced; the prediction stops at the abort", `depth ${depthBefore} m → ${depthAfter} m, prediction to ${past.lastPred.toFixed(1)} s, mission ended ${past.end.toFixed(1)} s`);

  step = "phone layout";
  const phone = await browser.newContext({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 2, isMobile: true, hasTouch: true });
  const pp = await phone.newPage();
  await pp.goto(stack.url, { waitUntil: "load" });
  await pp.waitForFunction(() => window.sepiidaStats().rows > 5, null, { timeout: 15000 });
  const abortBox = await pp.locator("#abort").boundingBox();
  if (!abortBox || abortBox.y > 844 || abortBox.height < 40) throw new Error(`ABORT is not on the phone's first screen: ${JSON.stringify(abortBox)}`);
  await pp.screenshot({ path: path.join(shots, "11-phone.png") });
  pass("phone layout: ABORT on the first screen", `at y ${abortBox.y.toFixed(0)}, ${abortBox.height.toFixed(0)} px high`);

  const lat = await page.evaluate(() => window.sepiidaStats());
  const r1 = (x) => (x === null ? "—" : x.toFixed(1));
  pass("latency", `vehicle → plot (above the fastest frame's vehicle → station leg) p50 ${r1(lat.vehicleToPlotAboveFastestMs.p50)} ms p95 ${r1(lat.vehicleToPlotAboveFastestMs.p95)} ms; station → plot p50 ${r1(lat.stationToPlotMs.p50)} ms p95 ${r1(lat.stationToPlotMs.p95)} ms (n ${lat.stationToPlotMs.n}); station → page p50 ${r1(lat.stationToPageMs.p50)} ms p95 ${r1(lat.stationToPageMs.p95)} ms`);
  if (consoleErrors.length) throw new Error(`the page logged errors: ${consoleErrors.join(" | ")}`);
  step = "the signing key never reaches the browser";
  if (keyHex.length !== 64) throw new Error(`the key file is not 32 bytes of hex: ${keyHex.length} characters`);
  if (leaks.length) throw new Error(`the signing key was sent to the browser in ${leaks.join(", ")}`);
  if (!sawParams) throw new Error("the responses searched for the key never held the parameter list");
  if (seenBytes < 100000) throw new Error(`only ${seenBytes} bytes of responses were searched for the key`);
  pass("the signing key never reached the browser", `${(seenBytes / 1e6).toFixed(1)} MB of HTTP bodies and WebSocket frames searched`);
}

let failed = null;
try {
  await main();
} catch (e) {
  failed = e;
}
if (browser) await browser.close().catch(() => {});
let flySummary = "";
if (stack) {
  await stop(stack.serve);
  flySummary = await stop(stack.fly);
}
clearTimeout(hardStop);
if (!failed && stack) {
  const overruns = field(flySummary, "host overruns");
  // The vehicle's loop is not ours to slow down.
  if (overruns === null) failed = new Error(`fly printed no summary:\n${flySummary}`);
  else pass("the vehicle's loop kept time", `host overruns ${overruns}, ${field(flySummary, "cycles")} cycles; fly: ${field(flySummary, "ended")}`);
}
fs.writeFileSync(path.join(shots, "results.txt"), results.join("\n") + "\n");
if (failed) {
  console.error(`e2e FAILED at step "${step}": ${failed.message}`);
  if (stack) {
    console.error(`--- serve stdout/stderr:\n${stack.serve.output().out}\n${stack.serve.output().err}`);
    console.error(`--- fly stdout/stderr:\n${stack.fly.output().out}\n${stack.fly.output().err}`);
  }
  console.log(`${results.length} passed, 1 failed`);
  process.exit(1);
}
console.log(`screenshots in ${path.relative(root, shots)}`);
console.log(`${results.length} passed, 0 failed`);
