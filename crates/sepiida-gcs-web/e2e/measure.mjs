// Measurements for docs/web-gcs.md: page load time, telemetry latency (station → page →
// plot), CPU of the `sepiida gcs serve` process idle and with three browsers open, and the
// vehicle's loop (host overruns) over the whole run. Prints one line per number.
//
//   cargo build -p sepiida && (cd crates/sepiida-gcs-web/e2e && node measure.mjs)
import { cpuSeconds, field, launchBrowser, scratch, startStack, stop } from "./lib.mjs";

const WINDOW_S = Number(process.env.MEASURE_S || 30);
const work = scratch("measure-work");
const stack = await startStack(work, { depthM: 3, durationS: 3 * WINDOW_S + 60 });
const pid = stack.serve.child.pid;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function cpuOver(seconds) {
  const c0 = cpuSeconds(pid), t0 = Date.now();
  await sleep(seconds * 1000);
  return (100 * (cpuSeconds(pid) - c0)) / ((Date.now() - t0) / 1000);
}

await sleep(3000);
const idle = await cpuOver(WINDOW_S);
console.log(`serve CPU, no browser: ${idle.toFixed(2)} % of one core over ${WINDOW_S} s`);

const browser = await launchBrowser();
const pages = [];
for (let i = 0; i < 3; i++) {
  const ctx = await browser.newContext({ viewport: { width: 1366, height: 900 } });
  const page = await ctx.newPage();
  await page.goto(stack.url, { waitUntil: "load" });
  const nav = await page.evaluate(() => {
    const n = performance.getEntriesByType("navigation")[0];
    return { dcl: n.domContentLoadedEventEnd, load: n.loadEventEnd, bytes: n.transferSize + performance.getEntriesByType("resource").reduce((a, r) => a + r.transferSize, 0) };
  });
  console.log(`page ${i + 1} load: DOMContentLoaded ${nav.dcl.toFixed(0)} ms, load ${nav.load.toFixed(0)} ms, ${nav.bytes} bytes`);
  pages.push(page);
}
await sleep(3000);
// Latency over the measured window only.
for (const p of pages) await p.evaluate(() => { stats.plotted = []; stats.vehiclePlot = []; stats.toPage = []; });
const three = await cpuOver(WINDOW_S);
console.log(`serve CPU, three browsers: ${three.toFixed(2)} % of one core over ${WINDOW_S} s`);
for (const [i, p] of pages.entries()) {
  const s = await p.evaluate(() => window.sepiidaStats());
  const r = (x) => (x === null ? "—" : x.toFixed(1));
  console.log(`page ${i + 1} vehicle → plotted above the fastest frame's vehicle → station leg: p50 ${r(s.vehicleToPlotAboveFastestMs.p50)} p95 ${r(s.vehicleToPlotAboveFastestMs.p95)} max ${r(s.vehicleToPlotAboveFastestMs.max)} ms (n ${s.vehicleToPlotAboveFastestMs.n})`);
  console.log(`page ${i + 1} vehicle → station above the fastest frame: p50 ${r(s.vehicleToStationAboveFastestMs.p50)} p95 ${r(s.vehicleToStationAboveFastestMs.p95)} max ${r(s.vehicleToStationAboveFastestMs.max)} ms`);
  console.log(`page ${i + 1} latency: station → page p50 ${r(s.stationToPageMs.p50)} p95 ${r(s.stationToPageMs.p95)} max ${r(s.stationToPageMs.max)} ms; station → plotted p50 ${r(s.stationToPlotMs.p50)} p95 ${r(s.stationToPlotMs.p95)} max ${r(s.stationToPlotMs.max)} ms (n ${s.stationToPlotMs.n})`);
}
await browser.close();
await stop(stack.serve);
const summary = await stop(stack.fly);
for (const label of ["wall time", "cycles", "host overruns", "skipped deadlines", "cycle time", "start lateness", "ended"]) {
  console.log(`fly ${label}: ${field(summary, label)}`);
}
