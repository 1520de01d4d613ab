// Shared by e2e.mjs and measure.mjs: start `sepiida fly --sim` and `sepiida gcs serve` on
// loopback, launch Debian's Chromium through playwright-core, stop everything at the end.
import { spawn, spawnSync } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

export const here = path.dirname(fileURLToPath(import.meta.url));
export const root = path.resolve(here, "../../..");

export function bin() {
  const b = process.env.SEPIIDA_BIN || path.join(root, "target/debug/sepiida");
  if (!fs.existsSync(b)) {
    throw new Error(`no sepiida binary at ${b}: run \`cargo build -p sepiida\` first, or set SEPIIDA_BIN`);
  }
  return b;
}

export function chromiumPath() {
  const c = process.env.CHROMIUM || "/usr/bin/chromium";
  if (!fs.existsSync(c)) {
    throw new Error(`no Chromium at ${c}: apt-get install -y chromium (or set CHROMIUM)`);
  }
  return c;
}

/// A fresh folder under target/.
export function scratch(name) {
  const d = path.join(root, "target", name);
  fs.rmSync(d, { recursive: true, force: true });
  fs.mkdirSync(d, { recursive: true });
  return d;
}

/// Start a process and wait for its first stdout line starting with `prefix`.
export function startProcess(label, args, prefix, { cwd, timeoutMs = 60000 } = {}) {
  return new Promise((resolve, reject) => {
    const child = spawn(bin(), args, { cwd, stdio: ["ignore", "pipe", "pipe"] });
    let out = "", err = "", done = false;
    const timer = setTimeout(() => {
      if (!done) { done = true; child.kill("SIGKILL"); reject(new Error(`${label} did not print "${prefix}" within ${timeoutMs} ms\nstdout:\n${out}\nstderr:\n${err}`)); }
    }, timeoutMs);
    child.stdout.on("data", (d) => {
      out += d;
      const line = out.split("\n").find((l) => l.startsWith(prefix));
      if (line && !done) {
        done = true; clearTimeout(timer);
        resolve({ child, value: line.slice(prefix.length).trim(), output: () => ({ out, err }) });
      }
    });
    child.stderr.on("data", (d) => { err += d; });
    child.on("exit", (code) => {
      if (!done) { done = true; clearTimeout(timer); reject(new Error(`${label} exited (${code}) before "${prefix}"\nstdout:\n${out}\nstderr:\n${err}`)); }
    });
  });
}

/// SIGINT, then wait for the exit (SIGKILL after `ms`); resolves with stdout.
export function stop(p, ms = 10000) {
  return new Promise((resolve) => {
    if (p.child.exitCode !== null) { resolve(p.output().out); return; }
    const t = setTimeout(() => p.child.kill("SIGKILL"), ms);
    p.child.on("exit", () => { clearTimeout(t); resolve(p.output().out); });
    p.child.kill("SIGINT");
  });
}

export function run(args, cwd) {
  const r = spawnSync(bin(), args, { cwd, encoding: "utf8" });
  if (r.status !== 0) throw new Error(`sepiida ${args.join(" ")} failed (${r.status}):\n${r.stdout}\n${r.stderr}`);
  return r.stdout;
}

/// Vehicle + station, on loopback, with a signing key (so the latency has a vehicle stamp).
export async function startStack(work, { depthM = 2, durationS = 300 } = {}) {
  const key = path.join(work, "glider.key");
  run(["gcs", "key", "generate", key], work);
  const fly = await startProcess("sepiida fly", [
    "fly", "--sim", "--listen", "127.0.0.1:0", "--data-dir", path.join(work, "vehicle"),
    "--key", key, "--depth", String(depthM), "--duration", String(durationS),
  ], "listening on ", { cwd: work });
  const serve = await startProcess("sepiida gcs serve", [
    "gcs", "--vehicle", fly.value, "--key", key, "serve", "--http", "127.0.0.1:0",
    "--logs-dir", path.join(work, "shore-logs"),
  ], "serving ", { cwd: work });
  return { fly, serve, url: serve.value, key };
}

export async function launchBrowser() {
  return chromium.launch({
    executablePath: chromiumPath(),
    headless: true,
    // What this machine needs (docs/web-gcs.md): no sandbox as root, and none of Chromium's
    // own network traffic, which the closed network refuses.
    args: [
      "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
    ],
  });
}

/// utime + stime of a process, in seconds.
export function cpuSeconds(pid) {
  const stat = fs.readFileSync(`/proc/${pid}/stat`, "utf8");
  const fields = stat.slice(stat.lastIndexOf(")") + 2).split(" ");
  const ticks = Number(fields[11]) + Number(fields[12]);
  const hz = Number(spawnSync("getconf", ["CLK_TCK"], { encoding: "utf8" }).stdout.trim()) || 100;
  return ticks / hz;
}

export function field(summary, label) {
  const line = summary.split("\n").find((l) => l.startsWith(label));
  return line ? line.slice(label.length).trim() : null;
}
