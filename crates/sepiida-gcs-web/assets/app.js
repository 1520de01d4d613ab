// Sepiida web ground station: the page. Plain JavaScript, no build step; uPlot for the plots.
// The server keeps the MAVLink session; this page only talks to it over /api and /ws.
"use strict";

const $ = (id) => document.getElementById(id);
const MAX_ROWS = 36000; // 1 h at the 10 Hz attitude rate
const COLORS = { live: "#003a9e", ref: "#000000", pred: "#d95f00", predUnder: "rgba(217, 95, 0, 0.45)", cmd: "#7a7a7a" };

// ------------------------------------------------------------------ small helpers

function fmt(x, digits, unit) {
  if (x === null || x === undefined || Number.isNaN(x)) return "—";
  const s = Number(x).toFixed(digits);
  return unit ? `${s} ${unit}` : s;
}

async function api(path, body) {
  const init = body === undefined
    ? { method: "GET" }
    : { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) };
  init.credentials = "same-origin";
  try {
    const r = await fetch(path, init);
    let j = null;
    try { j = await r.json(); } catch (_) { j = { ok: false, reason: `HTTP ${r.status}` }; }
    return { status: r.status, json: j };
  } catch (e) {
    return { status: 0, json: { ok: false, reason: `the ground station does not answer (${e.message})` } };
  }
}

let toastTimer = null;
function toast(text, kind) {
  const t = $("toast");
  t.textContent = text;
  t.className = kind || "";
  t.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { t.hidden = true; }, kind === "bad" ? 9000 : 4000);
}

// ------------------------------------------------------------------ tabs

function showTab(name) {
  for (const b of document.querySelectorAll("#tabs button")) b.classList.toggle("on", b.dataset.tab === name);
  for (const s of document.querySelectorAll("main > section")) s.hidden = s.id !== `tab-${name}`;
  if (name === "params" && !paramsLoaded) loadParams(false);
  if (name === "logs" && !logsLoaded) loadLogs();
  if (name === "mission") { resizePlots(); checkSoon(); }
  if (name === "live") { resizePlots(); dirty = true; }
}
for (const b of document.querySelectorAll("#tabs button")) b.addEventListener("click", () => showTab(b.dataset.tab));

// ------------------------------------------------------------------ live data

const live = { t: [], depth: [], pitch: [], ref: [], mass: [], massCmd: [], blad: [], bladCmd: [], batt: [] };
let state = null;         // the last state snapshot
let prediction = null;    // { hash, prediction } of the last Predict (or upload)
let vehicleMission = null;
let dirty = false;
let rowsSeen = 0;

// Latency, read by the end-to-end test and the measurement script: the station's receive
// time → the page's receive time, and → the frame that drew the row. Both clocks are this
// machine's when the browser runs on the station's machine (as in the tests); elsewhere
// they include the two machines' clock offset. The vehicle → station leg is also kept, from
// the MAVLink 2 signature timestamps, but the signature clocks agree with wall time only
// to some tens of ms (docs/web-gcs.md), so that one is not a latency measurement.
// `boot`: [vehicle time, the station's receive time minus the vehicle's flight-software
// time]: constant but for the vehicle → station leg's latency, and but for the vehicle's
// skipped control cycles (its clock counts cycles, so each skip moves the constant up by a
// period). Against the fastest frame of the 5 s before it, a frame's value is its latency
// less that fastest frame's (on loopback well under 1 ms); a skip inflates the next 5 s by
// one period, so the p95 is an upper bound.
// `vehiclePlot`: [vehicle time, the page's clock when the row was drawn minus the vehicle's
// time]: the same constant plus the whole vehicle → plot latency, read the same way.
const BASELINE_S = 5;
const stats = { plotted: [], vehiclePlot: [], toPage: [], toStation: [], boot: [], pending: [] };
function aboveFastest(samples) {
  const b = stats.boot, out = [];
  for (const [t, v] of samples) {
    let lo = Infinity, hi = 0, top = b.length;
    while (hi < top) { const m = (hi + top) >> 1; if (b[m][0] <= t) hi = m + 1; else top = m; }
    for (let i = hi - 1; i >= 0 && b[i][0] >= t - BASELINE_S; i--) lo = Math.min(lo, b[i][1]);
    if (lo !== Infinity) out.push(v - lo);
  }
  return out;
}
window.sepiidaStats = () => {
  const q = (a, p) => { if (!a.length) return null; const s = [...a].sort((x, y) => x - y); return s[Math.min(s.length - 1, Math.floor(p * s.length))]; };
  const sum = (a) => ({ n: a.length, p50: q(a, 0.5), p95: q(a, 0.95), max: a.length ? Math.max(...a) : null });
  return { vehicleToStationAboveFastestMs: sum(aboveFastest(stats.boot.slice(-3000))), vehicleToPlotAboveFastestMs: sum(aboveFastest(stats.vehiclePlot)), stationToPlotMs: sum(stats.plotted), stationToPageMs: sum(stats.toPage), signatureToStationMs: sum(stats.toStation), rows: rowsSeen, depthPoints: live.depth.filter((d) => d !== null).length };
};

// The vehicle's clock starts again with it: so does the latency baseline.
function clearLive() { for (const k of Object.keys(live)) live[k] = []; stats.boot = []; }

// `history`: the rows of the hello, received long ago: not a latency.
function addRows(rows, history = false) {
  const recv = Date.now();
  for (const r of rows) {
    const t = r[0];
    const n = live.t.length;
    // A restarted vehicle starts its clock again: start the plots again too.
    if (n && t < live.t[n - 1] - 5) clearLive();
    live.t.push(t); live.depth.push(r[1]); live.pitch.push(r[2]); live.ref.push(r[3]);
    live.mass.push(r[4]); live.massCmd.push(r[5]); live.blad.push(r[6]); live.bladCmd.push(r[7]); live.batt.push(r[8]);
    rowsSeen++;
    if (r[9]) stats.boot.push([t, r[9] - t * 1000]);
    if (history) continue;
    if (r[9]) stats.toPage.push(recv - r[9]);
    if (r[9]) stats.pending.push([r[9], t]);
    if (r[9] && r[10]) stats.toStation.push(r[9] - r[10]);
  }
  if (live.t.length > MAX_ROWS) {
    const cut = live.t.length - MAX_ROWS + 3600;
    for (const k of Object.keys(live)) live[k].splice(0, cut);
  }
  if (stats.toPage.length > 5000) stats.toPage.splice(0, 1000);
  if (stats.toStation.length > 5000) stats.toStation.splice(0, 1000);
  if (stats.boot.length > 20000) stats.boot.splice(0, 5000);
  dirty = true;
}

// ------------------------------------------------------------------ plots

function spanAtLeast(min, max, span) {
  if (min === null || max === null || !Number.isFinite(min) || !Number.isFinite(max)) return [0, Math.max(span, 1)];
  const pad = (max - min) * 0.05;
  let lo = min - pad, hi = max + pad;
  if (hi - lo < span) { const c = (hi + lo) / 2; lo = c - span / 2; hi = c + span / 2; }
  return [lo, hi];
}

function mkPlot(el, series, opts) {
  const width = Math.max(260, el.clientWidth || el.parentElement.clientWidth - 12);
  const o = {
    width, height: opts.height || 170,
    // A minimum span, so that sensor noise is not blown up to fill the plot.
    scales: { x: { time: false }, y: { dir: opts.ydir || 1, range: (u, min, max) => spanAtLeast(min, max, opts.minSpan || 0) } },
    axes: [
      { stroke: "#000", grid: { stroke: "#ccc" }, ticks: { stroke: "#000" }, label: opts.xlabel || "vehicle time (s)", font: "13px system-ui", labelFont: "13px system-ui" },
      { stroke: "#000", grid: { stroke: "#ccc" }, ticks: { stroke: "#000" }, font: "13px system-ui", size: 56 },
    ],
    series: [{ label: opts.xlabel || "t (s)" }].concat(series.map((s) => ({
      label: s.label, stroke: s.color, width: s.width || 2, dash: s.dash, spanGaps: true,
      points: { show: false }, value: (u, v) => (v === null || v === undefined ? "—" : v.toFixed(s.digits ?? 2)),
    }))),
    cursor: { drag: { x: false, y: false } },
    legend: { show: true, live: true },
  };
  const data = [[]].concat(series.map(() => []));
  const u = new uPlot(o, data, el);
  u._el = el;
  return u;
}

const plots = {};
function resizePlots() {
  for (const u of Object.values(plots)) {
    const w = u._el.parentElement.clientWidth - 12;
    if (w > 100 && Math.abs(w - u.width) > 2) u.setSize({ width: w, height: u.height });
  }
}
window.addEventListener("resize", () => { resizePlots(); dirty = true; });

function initPlots() {
  const phone = window.innerWidth < 600;
  const h = phone ? 140 : 170;
  // The prediction first, wide and pale, so that the live trace is drawn over it.
  plots.depth = mkPlot($("p-depth"), [
    { label: "predicted", color: COLORS.predUnder, width: 5, digits: 2 },
    { label: "depth", color: COLORS.live, digits: 2 },
  ], { ydir: -1, height: h, minSpan: 1 });
  plots.pitch = mkPlot($("p-pitch"), [
    { label: "predicted", color: COLORS.predUnder, width: 5, digits: 1 },
    { label: "pitch", color: COLORS.live, digits: 1 },
    { label: "reference", color: COLORS.ref, dash: [4, 4], digits: 1 },
  ], { height: h, minSpan: 10 });
  plots.mass = mkPlot($("p-mass"), [
    { label: "position", color: COLORS.live, digits: 2 },
    { label: "command", color: COLORS.cmd, dash: [4, 4], digits: 2 },
  ], { height: h, minSpan: 1 });
  plots.bladder = mkPlot($("p-bladder"), [
    { label: "volume", color: COLORS.live, digits: 1 },
    { label: "command", color: COLORS.cmd, dash: [4, 4], digits: 1 },
  ], { height: h, minSpan: 20 });
  plots.battery = mkPlot($("p-battery"), [{ label: "battery", color: COLORS.live, digits: 2 }], { height: phone ? 110 : 130, minSpan: 0.5 });
  plots.pDepth = mkPlot($("pp-depth"), [{ label: "depth", color: COLORS.pred, digits: 2 }], { ydir: -1, xlabel: "mission time (s)", minSpan: 1 });
  plots.pPitch = mkPlot($("pp-pitch"), [
    { label: "pitch", color: COLORS.pred, digits: 1 },
    { label: "reference", color: COLORS.ref, dash: [4, 4], digits: 1 },
  ], { xlabel: "mission time (s)", minSpan: 10 });
  plots.lvDepth = mkPlot($("lv-depth"), [{ label: "depth", color: COLORS.live, digits: 2 }], { ydir: -1, xlabel: "flight-software time (s)", minSpan: 1 });
  plots.lvPitch = mkPlot($("lv-pitch"), [
    { label: "pitch", color: COLORS.live, digits: 1 },
    { label: "reference", color: COLORS.ref, dash: [4, 4], digits: 1 },
  ], { xlabel: "flight-software time (s)" });
  plots.lvMass = mkPlot($("lv-mass"), [{ label: "mass", color: COLORS.live, digits: 2 }], { xlabel: "flight-software time (s)", minSpan: 1 });
  plots.lvBladder = mkPlot($("lv-bladder"), [{ label: "bladder", color: COLORS.live, digits: 1 }], { xlabel: "flight-software time (s)", minSpan: 20 });
}

function lowerBound(a, x) {
  let lo = 0, hi = a.length;
  while (lo < hi) { const m = (lo + hi) >> 1; if (a[m] < x) lo = m + 1; else hi = m; }
  return lo;
}

// Live columns [i0, n) and prediction points on one x axis: uPlot wants aligned data, so
// the two sorted x lists are merged and each series gets nulls where it has no point.
function merge(xs1, cols1, xs2, cols2) {
  const x = [], a = cols1.map(() => []), b = cols2.map(() => []);
  let i = 0, j = 0;
  while (i < xs1.length || j < xs2.length) {
    if (j >= xs2.length || (i < xs1.length && xs1[i] <= xs2[j])) {
      x.push(xs1[i]); cols1.forEach((c, k) => a[k].push(c[i])); cols2.forEach((_, k) => b[k].push(null)); i++;
    } else {
      x.push(xs2[j]); cols1.forEach((_, k) => a[k].push(null)); cols2.forEach((c, k) => b[k].push(c[j])); j++;
    }
  }
  return [x, a, b];
}

function overlay() {
  // The prediction is drawn over the live trace when it was made for the mission that is
  // on the vehicle and the start is known.
  if (!prediction || !state || state.mission_start_t_s === null || state.mission_start_t_s === undefined) return null;
  if (!vehicleMission || vehicleMission.hash !== prediction.hash) return null;
  const p = prediction.prediction, t0 = state.mission_start_t_s;
  // Once the mission has ended (aborted, stopped, complete) the prediction stops there: the
  // vehicle is no longer going where the mission would have taken it.
  const end = state.mission_end_t_s ?? null;
  let n = p.t_s.length;
  if (end !== null && end >= t0) n = lowerBound(p.t_s, end - t0 + 1e-9);
  return { t: p.t_s.slice(0, n).map((t) => t + t0), depth: p.depth_m.slice(0, n), pitch: p.pitch_deg.slice(0, n), ended: end !== null && end >= t0 };
}

function render() {
  requestAnimationFrame(render);
  // Rows that come while the plots are not shown are not "plotted" when the tab opens.
  if ($("tab-live").hidden) { stats.pending = []; return; }
  if (!dirty) return;
  dirty = false;
  const n = live.t.length;
  const win = Number($("window").value);
  const tEnd = n ? live.t[n - 1] : 0;
  const i0 = lowerBound(live.t, tEnd - win);
  const sl = (a) => a.slice(i0);
  const xs = sl(live.t);
  const ov = overlay();
  let px = [], pd = [], pp = [];
  let xMax = tEnd;
  if (ov) {
    // Show where the vehicle is going: the prediction a quarter-window ahead of now.
    const ahead = state && state.mode === "MISSION" ? win * 0.25 : 0;
    const j0 = lowerBound(ov.t, tEnd - win), j1 = lowerBound(ov.t, tEnd + ahead);
    px = ov.t.slice(j0, j1); pd = ov.depth.slice(j0, j1); pp = ov.pitch.slice(j0, j1);
    if (px.length) xMax = Math.max(tEnd, px[px.length - 1]);
    $("overlay-note").textContent = ov.ended
      ? "wide orange: the shore's prediction, up to where the mission ended"
      : "wide orange: the shore's prediction for this mission, a quarter-window ahead";
  } else {
    $("overlay-note").textContent = "";
  }
  const setX = (u, x, cols) => {
    u.setData([x].concat(cols), false);
    u.setScale("x", { min: Math.max(tEnd - win, x.length ? x[0] : 0), max: Math.max(xMax, (x[0] ?? 0) + 1) });
  };
  let [x, a, b] = merge(xs, [sl(live.depth)], px, [pd]);
  setX(plots.depth, x, [b[0], a[0]]);
  [x, a, b] = merge(xs, [sl(live.pitch), sl(live.ref)], px, [pp]);
  setX(plots.pitch, x, [b[0], a[0], a[1]]);
  setX(plots.mass, xs, [sl(live.mass), sl(live.massCmd)]);
  setX(plots.bladder, xs, [sl(live.blad), sl(live.bladCmd)]);
  setX(plots.battery, xs, [sl(live.batt)]);
  // The rows drawn by this frame: their latency from the station's receive time.
  const now = Date.now();
  for (const [rx, t] of stats.pending) { stats.plotted.push(now - rx); stats.vehiclePlot.push([t, now - t * 1000]); }
  stats.pending = [];
  if (stats.plotted.length > 5000) stats.plotted.splice(0, 1000);
  if (stats.vehiclePlot.length > 5000) stats.vehiclePlot.splice(0, 1000);
}

// ------------------------------------------------------------------ the bar and the feed

function setPill(el, text, cls) { el.textContent = text; el.className = `pill ${cls || ""}`; }

let wsOpen = false;
// What each mode means at a glance; the raw name is in data-mode.
const MODE_TEXT = { IDLE: "IDLE", MISSION: "MISSION", COMPLETE: "COMPLETE", ABORT: "ABORTED · rising", SURFACED: "SURFACED" };
function showState() {
  const s = state;
  const mode = $("mode");
  if (!wsOpen) { mode.textContent = "NO SERVER"; mode.className = "badge m-LOST"; }
  else if (!s || !s.link.ok) { mode.textContent = s && s.mode ? `NO LINK (${s.mode})` : "NO LINK"; mode.className = "badge m-LOST"; }
  else { mode.textContent = MODE_TEXT[s.mode] || s.mode || "?"; mode.className = `badge m-${s.mode}`; }
  mode.dataset.mode = wsOpen && s && s.link.ok ? s.mode || "" : "LOST";
  if (!s) return;
  setPill($("armed"), s.armed ? "ARMED" : "disarmed", s.armed ? "warn" : "");
  const l = s.link;
  const age = l.heartbeat_age_s === null ? "never" : `${l.heartbeat_age_s.toFixed(1)} s`;
  if (l.ok) setPill($("link"), `link ok · ${age} · loss ${l.loss_pct.toFixed(0)}%`, l.loss_pct > 10 ? "warn" : "good");
  else setPill($("link"), `NO LINK · last heartbeat ${age}${l.port_closed ? " · nothing listens there" : ""}${l.bad_signatures ? " · wrong key?" : ""}`, "bad");
  const h = (v, name) => (v === null || v === undefined ? `${name} ?` : v ? `${name} ok` : `${name} FAILED`);
  const sensorsOk = s.pitch_healthy !== false && s.depth_healthy !== false;
  setPill($("sensors"), `${h(s.pitch_healthy, "pitch")} · ${h(s.depth_healthy, "depth")}`, sensorsOk ? (s.pitch_healthy ? "good" : "") : "bad");
  setPill($("battery"), `battery ${fmt(s.battery_v, 2, "V")}`, "");
  $("depth").textContent = `depth ${fmt(s.depth_m, 2, "m")}`;
  $("pitch").textContent = `pitch ${fmt(s.pitch_deg, 1)}°`;
  $("step").textContent = s.step !== null && s.step !== undefined ? `step ${s.step}` : "";
  $("start").disabled = !l.ok || s.mode === "MISSION";
  $("stop").disabled = !l.ok || s.mode !== "MISSION";
}

function addText(t, local) {
  const li = document.createElement("li");
  li.className = t.abort ? "abort" : t.error ? "error" : local ? "local" : "";
  const sev = document.createElement("span");
  sev.className = "sev";
  const at = t.vehicle_t_s !== null && t.vehicle_t_s !== undefined ? `${t.vehicle_t_s.toFixed(1)} s ` : "";
  sev.textContent = `${at}${local ? "STATION" : t.severity} `;
  li.appendChild(sev);
  li.appendChild(document.createTextNode(t.text));
  const list = $("feed-list");
  list.insertBefore(li, list.firstChild);
  while (list.children.length > 300) list.removeChild(list.lastChild);
  const last = $("lasttext");
  last.textContent = `${local ? "station" : "vehicle"}: ${t.text}`;
  last.className = t.abort ? "abort" : "";
}

// ------------------------------------------------------------------ the WebSocket

let ws = null, backoff = 500;
function connect() {
  const win = Number($("window").value);
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws?history_s=${win}`);
  ws.onopen = () => { wsOpen = true; backoff = 500; showState(); };
  ws.onclose = () => { wsOpen = false; showState(); setTimeout(connect, backoff); backoff = Math.min(backoff * 2, 5000); };
  ws.onmessage = (ev) => {
    let m;
    try { m = JSON.parse(ev.data); } catch (_) { return; }
    switch (m.type) {
      case "hello":
        clearLive(); addRows(m.rows, true);
        $("feed-list").textContent = "";
        for (const t of m.texts) addText(t);
        state = m.state; showState();
        break;
      case "rows": addRows(m.rows); break;
      case "text": addText(m.text); break;
      case "state": state = m.state; showState(); break;
      case "mission": onMission(m); break;
      case "log": onLogProgress(m.name, m.download); break;
      case "param": onParamChanged(m.name, m.value); break;
    }
  };
}
// A ping now and then: keeps idle proxies from closing the socket.
setInterval(() => { if (ws && ws.readyState === 1) ws.send(JSON.stringify({ type: "ping", t: performance.now() })); }, 15000);
$("window").addEventListener("change", () => { dirty = true; if (ws) ws.close(); });

// ------------------------------------------------------------------ commands

function confirmBox(title, text, yes) {
  return new Promise((resolve) => {
    const d = $("confirm-dialog");
    $("confirm-title").textContent = title;
    $("confirm-text").textContent = text;
    $("confirm-yes").textContent = yes;
    const done = (v) => { d.close(); $("confirm-yes").onclick = null; $("confirm-no").onclick = null; resolve(v); };
    $("confirm-yes").onclick = () => done(true);
    $("confirm-no").onclick = () => done(false);
    d.onclose = () => resolve(false);
    d.showModal();
    $("confirm-yes").focus();
  });
}

async function command(action) {
  const r = await api("/api/command", { action });
  const j = r.json;
  if (j.ok) {
    toast(j.message, "good");
    addText({ text: j.message, severity: "", vehicle_t_s: null }, true);
  } else {
    toast(j.reason, "bad");
    addText({ text: `${action} refused: ${j.reason}`, error: true, severity: "", vehicle_t_s: null }, true);
  }
  return j.ok;
}

$("abort").addEventListener("click", () => { $("abort-dialog").showModal(); $("abort-yes").focus(); });
$("abort-no").addEventListener("click", () => $("abort-dialog").close());
$("abort-yes").addEventListener("click", async () => { $("abort-dialog").close(); await command("abort"); });
$("start").addEventListener("click", async () => {
  const name = vehicleMission && vehicleMission.name ? `“${vehicleMission.name}”` : "the mission loaded on the vehicle";
  if (await confirmBox("Start the mission?", `The vehicle starts ${name} now.`, "Start")) command("start");
});
$("stop").addEventListener("click", async () => {
  if (await confirmBox("Stop the mission?", "The vehicle stops the mission and holds its actuators where they are (it does not surface: use ABORT for that).", "Stop and hold")) command("stop");
});

// ------------------------------------------------------------------ mission

const EXAMPLE = `# Hold level, then track a ±20° pitch sine with the PID (paper §6).
[mission]
name = "pitch-sine-20"
description = "PID tracking of a ±20° pitch sine, period 40 s"
time_limit_s = 200

[[step]]
kind = "hold_pitch"
pitch_deg = 0.0
duration_s = 10.0
controller = "pid"

[[step]]
kind = "pitch_sine"
amplitude_deg = 20.0
period_s = 40.0
cycles = 2
controller = "pid"
`;

const editor = $("editor");
let checkTimer = null, checkSeq = 0, lastValid = false;
function checkSoon() { clearTimeout(checkTimer); checkTimer = setTimeout(checkNow, 250); }
editor.addEventListener("input", () => { localStorage.setItem("sepiida.draft", editor.value); checkSoon(); });

function gotoLine(line) {
  const lines = editor.value.split("\n");
  let start = 0;
  for (let i = 0; i < line - 1 && i < lines.length; i++) start += lines[i].length + 1;
  editor.focus();
  editor.setSelectionRange(start, start + (lines[line - 1] || "").length);
  const lh = parseFloat(getComputedStyle(editor).lineHeight) || 20;
  editor.scrollTop = Math.max(0, (line - 4) * lh);
}

function showProblem(p, prefix) {
  const c = $("check");
  c.className = "err";
  c.textContent = "";
  const where = p.line ? `line ${p.line}: ` : "";
  if (p.line) {
    const a = document.createElement("a");
    a.href = "#";
    a.textContent = `${prefix || ""}${where}`;
    a.onclick = (e) => { e.preventDefault(); gotoLine(p.line); };
    c.appendChild(a);
  } else if (prefix) c.appendChild(document.createTextNode(prefix));
  c.appendChild(document.createTextNode(p.message));
  editor.classList.add("invalid");
}

async function checkNow() {
  const seq = ++checkSeq;
  const text = editor.value;
  if (!text.trim()) { $("check").className = ""; $("check").textContent = "Type or load a mission."; return; }
  const r = await api("/api/mission/check", { text });
  if (seq !== checkSeq) return; // a newer check is on its way
  const j = r.json;
  lastValid = !!j.ok;
  if (j.ok) {
    const s = j.summary;
    const c = $("check");
    c.className = "ok";
    c.textContent = `valid: ${s.name}, ${s.steps.length} step${s.steps.length === 1 ? "" : "s"} (${s.steps.map((x) => x.kind).join(", ")}), time limit ${s.time_limit_s} s — checked against ${j.checked_against}`;
    editor.classList.remove("invalid");
  } else if (j.problem) showProblem(j.problem);
  else { $("check").className = "err"; $("check").textContent = j.reason || "the check failed"; }
}

function plotPrediction(p) {
  const ref = p.pitch_ref_deg.map((v) => (v === null ? null : v));
  plots.pDepth.setData([p.t_s, p.depth_m]);
  plots.pPitch.setData([p.t_s, p.pitch_deg, ref]);
  $("predict-summary").textContent = `${p.end}; ${p.simulated_s.toFixed(0)} s simulated in ${(p.wall_ms / 1000).toFixed(2)} s, from ${p.start_depth_m.toFixed(1)} m, deepest ${p.max_depth_m.toFixed(1)} m`;
  $("predict-summary").className = p.completes ? "" : "muted bad";
}

$("m-predict").addEventListener("click", async () => {
  const b = $("m-predict");
  b.disabled = true; b.textContent = "Predicting…";
  const r = await api("/api/mission/predict", { text: editor.value });
  b.disabled = false; b.textContent = "Predict";
  const j = r.json;
  if (j.ok) { prediction = { hash: j.hash, prediction: j.prediction }; plotPrediction(j.prediction); dirty = true; toast(`prediction: ${j.prediction.end}`, j.prediction.completes ? "good" : "bad"); }
  else if (j.problem) { showProblem(j.problem, "cannot predict: "); toast("the mission does not pass the check", "bad"); }
  else toast(j.reason, "bad");
});

$("m-upload").addEventListener("click", async () => {
  const b = $("m-upload");
  b.disabled = true; b.textContent = "Uploading…";
  const r = await api("/api/mission/upload", { text: editor.value });
  b.disabled = false; b.textContent = "Upload to vehicle";
  const j = r.json;
  if (j.ok) {
    toast(j.message, "good");
    addText({ text: `uploaded: ${j.message}`, vehicle_t_s: null }, true);
    const last = await api("/api/mission/last");
    if (last.json.prediction && last.json.prediction.hash === j.hash) prediction = last.json.prediction;
  } else {
    if (j.problem) showProblem(j.problem, "not sent: ");
    else { $("check").className = "err"; $("check").textContent = `the vehicle refused it: ${j.reason}`; }
    toast(j.reason, "bad");
  }
});

$("m-last").addEventListener("click", async () => {
  const r = await api("/api/mission/last");
  if (r.json.text) { editor.value = r.json.text; checkSoon(); if (r.json.prediction && r.json.prediction.hash === r.json.hash) { prediction = r.json.prediction; plotPrediction(prediction.prediction); } }
  else toast("nothing has been uploaded from this station yet", "");
});
$("m-example").addEventListener("click", () => { editor.value = EXAMPLE; checkSoon(); });
$("m-vehicle").addEventListener("click", async () => {
  const r = await api("/api/mission/vehicle");
  if (!r.json.ok) { toast(r.json.reason, "bad"); return; }
  showVehicleMission(r.json.mission);
  if (r.json.mission.text !== null && await confirmBox("Load into the editor?", "Replace the editor's text with the vehicle's mission?", "Load")) {
    editor.value = r.json.mission.text; checkSoon();
  }
});

function showVehicleMission(vm) {
  vehicleMission = vm;
  const pre = $("vehicle-mission");
  if (!vm || vm.text === null) { $("vehicle-mission-name").textContent = "no mission loaded on the vehicle"; pre.hidden = true; return; }
  $("vehicle-mission-name").textContent = `${vm.name || "(does not parse here)"} — read ${new Date(vm.read_unix_ms).toLocaleTimeString()}`;
  pre.textContent = vm.text; pre.hidden = false;
  dirty = true;
}

function onMission(m) {
  const before = vehicleMission;
  showVehicleMission(m.mission);
  if (!m.by_us && before) {
    $("notice-text").textContent = `The mission on the vehicle changed (not from this station): ${m.mission.name || (m.mission.text === null ? "none" : "unnamed")}.`;
    $("notice").hidden = false;
  }
}
$("notice-dismiss").addEventListener("click", () => { $("notice").hidden = true; });
$("notice-show").addEventListener("click", () => { $("notice").hidden = true; showTab("mission"); });

// ------------------------------------------------------------------ parameters

let paramsLoaded = false;
const paramRows = new Map();

async function loadParams(refresh) {
  $("param-note").textContent = "reading…";
  const r = await api(`/api/params${refresh ? "?refresh=1" : ""}`);
  if (!r.json.ok) { $("param-note").textContent = r.json.reason; return; }
  paramsLoaded = true;
  $("param-note").textContent = `${r.json.params.length} parameters, read ${new Date(r.json.read_unix_ms).toLocaleTimeString()}`;
  const body = $("param-table").querySelector("tbody");
  body.textContent = "";
  paramRows.clear();
  for (const p of r.json.params) body.appendChild(paramRow(p));
  filterParams();
}

function paramRow(p) {
  const tr = document.createElement("tr");
  tr.dataset.search = `${p.name} ${p.description || ""}`.toLowerCase();
  const td = (text, cls) => { const d = document.createElement("td"); d.textContent = text; if (cls) d.className = cls; tr.appendChild(d); return d; };
  td(p.name, "name");
  const vcell = td("", p.changed ? "value changed" : "value");
  const input = document.createElement("input");
  input.type = "text"; input.inputMode = "decimal"; input.value = String(p.value); input.name = p.name;
  input.setAttribute("aria-label", `${p.name} value`);
  const set = document.createElement("button");
  set.textContent = "Set";
  vcell.appendChild(input); vcell.appendChild(document.createTextNode(" ")); vcell.appendChild(set);
  const result = td("", "result");
  td(p.default === undefined ? "—" : String(p.default));
  td(p.min === undefined ? "—" : `[${p.min}, ${p.max}]${p.kind === "integer" ? " whole" : p.kind === "flag" ? " 0/1" : ""}`);
  td(p.unit || "", "unit-col");
  td(p.description || "", "desc");
  const doSet = async () => {
    const value = Number(input.value.trim());
    if (input.value.trim() === "" || !Number.isFinite(value)) { result.textContent = "not a number"; result.className = "result bad"; return; }
    set.disabled = true; result.textContent = "setting…"; result.className = "result";
    const r = await api("/api/params/set", { name: p.name, value });
    set.disabled = false;
    if (r.json.ok) { result.textContent = `set to ${r.json.value}`; result.className = "result good"; input.value = String(r.json.value); vcell.className = r.json.value !== p.default ? "value changed" : "value"; }
    else {
      const kept = r.json.kept !== undefined && r.json.kept !== null ? ` — it stays ${r.json.kept}` : "";
      const why = /refused/.test(r.json.reason) ? r.json.reason : `refused: ${r.json.reason}`;
      result.textContent = `${why}${kept}`; result.className = "result bad";
      if (r.json.kept !== undefined && r.json.kept !== null) input.value = String(r.json.kept);
    }
  };
  set.addEventListener("click", doSet);
  input.addEventListener("keydown", (e) => { if (e.key === "Enter") doSet(); });
  paramRows.set(p.name, { input, vcell, p });
  return tr;
}

function onParamChanged(name, value) {
  const r = paramRows.get(name);
  if (r && document.activeElement !== r.input) { r.input.value = String(value); r.vcell.className = value !== r.p.default ? "value changed" : "value"; }
}

function filterParams() {
  const f = $("param-filter").value.trim().toLowerCase();
  for (const tr of $("param-table").querySelectorAll("tbody tr")) tr.hidden = f !== "" && !tr.dataset.search.includes(f);
}
$("param-filter").addEventListener("input", filterParams);
$("param-refresh").addEventListener("click", () => loadParams(true));

// ------------------------------------------------------------------ logs

let logsLoaded = false;
const logRows = new Map();

function bytes(n) { return n >= 1 << 20 ? `${(n / (1 << 20)).toFixed(1)} MiB` : n >= 1024 ? `${(n / 1024).toFixed(1)} KiB` : `${n} B`; }

async function loadLogs() {
  $("log-note").textContent = "listing…";
  const r = await api("/api/logs");
  if (!r.json.ok) { $("log-note").textContent = r.json.reason; return; }
  logsLoaded = true;
  const n = r.json.logs.length;
  $("log-note").textContent = `${n} log${n === 1 ? "" : "s"} on the vehicle; downloads go to ${r.json.folder} on the station`;
  const body = $("log-table").querySelector("tbody");
  body.textContent = "";
  logRows.clear();
  for (const l of r.json.logs) body.appendChild(logRow(l));
}

function logRow(l) {
  const tr = document.createElement("tr");
  const td = (t) => { const d = document.createElement("td"); d.textContent = t; tr.appendChild(d); return d; };
  td(l.name);
  td(bytes(l.size));
  const shore = td("");
  const prog = document.createElement("progress");
  prog.max = Math.max(1, l.size); prog.value = Math.min(l.held, l.size);
  const label = document.createElement("span");
  shore.appendChild(prog); shore.appendChild(document.createTextNode(" ")); shore.appendChild(label);
  const actions = td("");
  const dl = document.createElement("button");
  const save = document.createElement("a");
  const view = document.createElement("button");
  view.textContent = "View";
  save.textContent = "Save to this computer"; save.href = `/api/logs/file/${encodeURIComponent(l.name)}`; save.setAttribute("download", l.name);
  actions.appendChild(dl); actions.appendChild(document.createTextNode(" ")); actions.appendChild(view); actions.appendChild(document.createTextNode(" ")); actions.appendChild(save);
  const row = { l, prog, label, dl, view, save };
  logRows.set(l.name, row);
  showLogRow(row, l.held, l.size, l.download);
  dl.addEventListener("click", async () => {
    dl.disabled = true;
    const r = await api("/api/logs/download", { name: l.name });
    if (!r.json.ok) { dl.disabled = false; toast(r.json.reason, "bad"); }
  });
  view.addEventListener("click", () => viewLog(l.name));
  return tr;
}

function showLogRow(row, held, size, d) {
  const running = d && d.state === "running";
  const s = d && d.size ? d.size : size;
  // Not running: what is on the shore's disk now (a file may have been cut or removed).
  const got = running ? d.got : held;
  row.prog.max = Math.max(1, s); row.prog.value = Math.min(got, s);
  let text = `${bytes(got)} (${s ? Math.floor((100 * got) / s) : 0}%)`;
  if (running && d.resumed_at) text += `, resumed at ${bytes(d.resumed_at)}`;
  if (d && d.state.startsWith("failed")) text += ` — ${d.state}`;
  if (d && d.state === "done" && got >= s) text += " — downloaded";
  row.label.textContent = text;
  row.dl.disabled = running;
  row.dl.textContent = running ? "Downloading…" : got > 0 && got < s ? "Resume download" : got >= s && s > 0 ? "Download again" : "Download";
  row.view.disabled = got === 0;
  row.save.hidden = got === 0;
}

function onLogProgress(name, d) {
  const row = logRows.get(name);
  if (row) showLogRow(row, d.got, row.l.size, d);
  if (d.state === "done") toast(`${name} downloaded (${bytes(d.got)})`, "good");
  else if (d.state.startsWith("failed")) toast(`${name}: ${d.state}`, "bad");
}

async function viewLog(name) {
  $("viewer-note").textContent = "reading…";
  const r = await api(`/api/logs/plot/${encodeURIComponent(name)}`);
  if (!r.json.ok) { $("viewer-note").textContent = r.json.reason; return; }
  const p = r.json.plot;
  $("viewer-title").textContent = `Log viewer: ${p.name}`;
  $("viewer-note").textContent = `${p.cycles} cycle records, ${p.state}`;
  plots.lvDepth.setData([p.t_s, p.depth_m]);
  plots.lvPitch.setData([p.t_s, p.pitch_deg, p.pitch_ref_deg]);
  plots.lvMass.setData([p.t_s, p.mass_cm]);
  plots.lvBladder.setData([p.t_s, p.bladder_cm3]);
  const ol = $("viewer-events");
  ol.textContent = "";
  for (const [t, kind, text] of p.events.slice(0, 200)) {
    const li = document.createElement("li");
    li.textContent = `${t.toFixed(1)} s ${kind} ${text}`;
    ol.appendChild(li);
  }
  resizePlots();
}
$("log-refresh").addEventListener("click", loadLogs);

// ------------------------------------------------------------------ start

async function start() {
  initPlots();
  editor.value = localStorage.getItem("sepiida.draft") || "";
  const s = await api("/api/state");
  if (s.json.ok) {
    state = s.json.state;
    if (s.json.vehicle_mission) showVehicleMission(s.json.vehicle_mission);
    if (!editor.value) editor.value = s.json.last_uploaded || EXAMPLE;
    const last = await api("/api/mission/last");
    if (last.json.prediction) prediction = last.json.prediction;
  }
  if (!editor.value) editor.value = EXAMPLE;
  connect();
  requestAnimationFrame(render);
  setInterval(() => {
    const st = window.sepiidaStats();
    $("rate").textContent = st.stationToPlotMs.n ? `station → plot ${Math.round(st.stationToPlotMs.p50)} ms (median)` : "";
  }, 2000);
}
start();
