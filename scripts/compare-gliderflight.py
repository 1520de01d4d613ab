#!/usr/bin/env python3
"""Side-by-side comparison of `sepiida ident glider` with gliderflight on a Slocum dive.

Runs, in one process and on the same files:
  - gliderflight 1.2.1 (Merckelbach; PyPI, MIT), its own workflow: dbdreader's CTD sync,
    TEOS-10 in-situ density (gsw.rho_t_exact), SteadyStateCalibrate / DynamicCalibrate fitting
    Cd0 and mg at Vg = 60/1024 m³, ah 3.8, Cd1 10.5, rho0 1024, samples 10-30 m (P in dbar);
  - `sepiida ident glider` with the same free parameters (steady, dynamic), and our best
    model (dynamic, hull compressibility free);
each on all samples and fitted on the first half / scored on the second (the selected
samples split by time: the first ceil(n/2) fitted), and prints Cd0, mg, the RMS and mean of
the vertical-velocity residual (model - measured, cm/s) and the wall time of each fit.

Needs: pip install dbdreader==0.6.3 gsw==3.6.23 gliderflight==1.2.1 (numpy, scipy come with
them), the glider files (.ci/fetch-glider-data), and a release build of sepiida (built here
with cargo when missing).

Usage: scripts/compare-gliderflight.py [--data DIR] [--stem NAME] [--depth MIN..MAX]
                                       [--sepiida BINARY] [--no-gf-dynamic]
  DIR: the folder .ci/fetch-glider-data filled (default $SEPIIDA_GLIDER_DATA), whose slocum/
  holds NAME.dbd, NAME.ebd and cac/. --no-gf-dynamic skips gliderflight's dynamic
  calibrations (about 85 s each on a 2-core machine).
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version

import numpy as np

try:
    import dbdreader
    import gliderflight
    import gsw
except ImportError as e:  # say what to install, then fail
    sys.exit(f"compare-gliderflight: {e}; pip install dbdreader==0.6.3 gsw==3.6.23 gliderflight==1.2.1")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VG = 60 / 1024
DEPTH = "10..30"
K1, K2 = 0.2, 0.98


def load(slocum_dir, stem):
    """gliderflight's input as its users build it: CTD-synced flight data, TEOS-10 density."""
    files = [os.path.join(slocum_dir, stem + ext) for ext in (".dbd", ".ebd")]
    for f in files:
        if not os.path.exists(f):
            sys.exit(f"compare-gliderflight: {f} is missing (run .ci/fetch-glider-data)")
    dbd = dbdreader.MultiDBD(filenames=files, cacheDir=os.path.join(slocum_dir, "cac"))
    tctd, C, T, P, pitch, vb, lat, lon = dbd.get_CTD_sync(
        "m_pitch", "m_ballast_pumped", "m_gps_lat", "m_gps_lon"
    )
    SP = gsw.SP_from_C(C * 10, T, P * 10)
    SA = gsw.SA_from_SP(SP, P * 10, lon, lat)
    rho = gsw.rho_t_exact(SA, T, P * 10)
    ok = np.isfinite(rho) & np.isfinite(pitch) & np.isfinite(vb)
    return dict(t=tctd[ok], P=P[ok], pitch=pitch[ok], vb=vb[ok], rho=rho[ok]), files


def masks(d, dmin, dmax):
    """Selected samples (dmin-dmax m, P in dbar) and the first-half / second-half split."""
    sel = (d["P"] * 10 >= dmin) & (d["P"] * 10 <= dmax)
    idx = np.where(sel)[0]
    n_fit = (len(idx) + 1) // 2
    first = np.zeros_like(sel)
    first[idx[:n_fit]] = True
    second = np.zeros_like(sel)
    second[idx[n_fit:]] = True
    return sel, first, second


def gf_run(d, kind, fit_mask, score_mask):
    """One gliderflight calibration; returns Cd0, mg, stats on the fitted and scored samples, wall."""
    if kind == "steady":
        gm = gliderflight.SteadyStateCalibrate(rho0=1024)
    else:
        gm = gliderflight.DynamicCalibrate(rho0=1024, k1=K1, k2=K2, dt=1)
    gm.define(ah=3.8, Cd1=10.5, Vg=VG, mg=60, Cd0=0.15)
    gm.set_input_data(d["t"], d["P"], d["pitch"], d["vb"], d["rho"])
    gm.set_mask(~fit_mask)  # gliderflight masks what is left out
    t0 = time.perf_counter()
    r = gm.calibrate("Cd0", "mg")
    wall = time.perf_counter() - t0
    gm.define(**r)
    gm.solve()
    res = -gm.w  # gliderflight's w is measured - modelled; we report model - measured

    def stats(m):
        x = res[m]
        return math.sqrt(np.mean(x ** 2)) * 100, np.mean(x) * 100, int(m.sum())

    return dict(cd0=r["Cd0"], mg=r["mg"], fit=stats(fit_mask), score=stats(score_mask), wall=wall)


def sepiida(binary, files, extra):
    """One `sepiida ident glider` run; its numbers from fit.csv and parameters.csv."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [binary, "ident", "glider", files[0], "--depth", DEPTH, "--out", out, "--no-plots"]
        cmd += extra
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            sys.exit(f"compare-gliderflight: {' '.join(cmd)} failed:\n{p.stderr}")
        fit = {k: v for k, v in csv.reader(open(os.path.join(out, "fit.csv"))) if k != "key"}
        params = {row["name"]: row for row in csv.DictReader(open(os.path.join(out, "parameters.csv")))}

    def stats(kind):
        key = f"rms_{kind}_cm_s"
        if key not in fit:
            return None
        return float(fit[key]), float(fit[f"mean_{kind}_cm_s"]), int(fit[f"n_{kind}"])

    return dict(
        cd0=float(params["cd0"]["value"]),
        mg=float(params["mass_kg"]["value"]),
        compress=float(params["compress_per_pa"]["value"]),
        fit=stats("fitted"),
        score=stats("held_out"),
        wall=float(fit["fit_wall_s"]),
        process=wall,
        cmd=" ".join(["sepiida"] + cmd[1:3] + [os.path.basename(files[0])] + cmd[4:6] + extra),
    )


def row(tool, workflow, r):
    f = "{:>7.4f} {:>+7.4f} {:>5d}"
    fit = f.format(*r["fit"]) if r["fit"] else " " * 21
    score = f.format(*r["score"]) if r.get("score") else " " * 21
    wall = f"{r['wall']:8.3f}"
    if "process" in r:
        wall += f" ({r['process']:.2f})"
    print(f"{tool:<12} {workflow:<34} {r['cd0']:7.4f} {r['mg']:8.3f}  {fit}  {score}  {wall}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=os.environ.get("SEPIIDA_GLIDER_DATA"))
    ap.add_argument("--stem", default="sebastian-2014-204-05-000")
    ap.add_argument("--sepiida", default=os.path.join(ROOT, "target", "release", "sepiida"))
    ap.add_argument("--depth", default="10..30", help="depth window MIN..MAX, m (default 10..30)")
    ap.add_argument("--no-gf-dynamic", action="store_true")
    a = ap.parse_args()
    global DEPTH
    DEPTH = a.depth
    try:
        dmin, dmax = (float(x) for x in a.depth.split(".."))
    except ValueError:
        sys.exit(f"compare-gliderflight: --depth {a.depth!r}: expected MIN..MAX in metres, e.g. 10..30")
    if not a.data:
        sys.exit("compare-gliderflight: give --data DIR or set SEPIIDA_GLIDER_DATA (.ci/fetch-glider-data prints it)")
    if not os.path.exists(a.sepiida):
        subprocess.run(["cargo", "build", "--release", "-p", "sepiida", "--locked"], cwd=ROOT, check=True)
    print(f"gliderflight {version('gliderflight')}, dbdreader {version('dbdreader')}, gsw {version('gsw')}, "
          f"numpy {np.__version__}; sepiida: {a.sepiida}")
    d, files = load(os.path.join(a.data, "slocum"), a.stem)
    sel, first, second = masks(d, dmin, dmax)
    if sel.sum() < 20:
        sys.exit(f"compare-gliderflight: {a.stem}: only {sel.sum()} CTD samples between {dmin:g} and "
                 f"{dmax:g} m; nothing to compare (choose another file or --depth)")
    print(f"{a.stem}: {len(d['t'])} CTD samples, {sel.sum()} between {dmin:g} and {dmax:g} m "
          f"({first.sum()} fitted / {second.sum()} scored in the half split)\n")
    print(f"{'tool':<12} {'workflow':<34} {'Cd0':>7} {'mg (kg)':>8}  "
          f"{'fitted: RMS   mean     n':<21}  {'held out: RMS  mean   n':<21}  fit wall s (process)")
    results = {}
    same = ["--free", "cd0,mass", "--fix", "ah=3.8,cd1=10.5,volume=%r" % VG]
    results["gf steady"] = gf_run(d, "steady", sel, sel)
    row("gliderflight", "steady, all samples", results["gf steady"])
    results["our steady"] = sepiida(a.sepiida, files, ["--model", "steady"] + same)
    row("sepiida", "steady, all samples", results["our steady"])
    results["gf steady half"] = gf_run(d, "steady", first, second)
    row("gliderflight", "steady, fit 1st half", results["gf steady half"])
    results["our steady half"] = sepiida(a.sepiida, files, ["--model", "steady", "--split", "0.5"] + same)
    row("sepiida", "steady, fit 1st half", results["our steady half"])
    dyn = ["--model", "dynamic", "--added-mass", f"{K1},{K2}"]
    if not a.no_gf_dynamic:
        results["gf dynamic"] = gf_run(d, "dynamic", sel, sel)
        row("gliderflight", f"dynamic k1 {K1} k2 {K2}, all samples", results["gf dynamic"])
    results["our dynamic"] = sepiida(a.sepiida, files, dyn + same)
    row("sepiida", f"dynamic k1 {K1} k2 {K2}, all samples", results["our dynamic"])
    if not a.no_gf_dynamic:
        results["gf dynamic half"] = gf_run(d, "dynamic", first, second)
        row("gliderflight", "dynamic, fit 1st half", results["gf dynamic half"])
    results["our dynamic half"] = sepiida(a.sepiida, files, dyn + ["--split", "0.5"] + same)
    row("sepiida", "dynamic, fit 1st half", results["our dynamic half"])
    best = dyn + ["--split", "0.5", "--free", "cd0,mass,compress", "--fix", "ah=3.8,cd1=10.5,volume=%r" % VG]
    results["our best half"] = sepiida(a.sepiida, files, best)
    row("sepiida", "best: dynamic + compress, fit 1st", results["our best half"])
    b = results["our best half"]
    print(f"\n  (best model: compressibility {b['compress']:.3e} 1/Pa)")
    print("  our command lines:")
    for k in ("our steady", "our steady half", "our dynamic", "our best half"):
        print("   ", results[k]["cmd"])

    gs, os_ = results["gf steady"], results["our steady"]
    print("\nchecks:")
    print(f"  steady optimum: Cd0 {os_['cd0']:.4f} vs {gs['cd0']:.4f} (|d| {abs(os_['cd0'] - gs['cd0']):.4f}, "
          f"limit 0.002); RMS {os_['fit'][0]:.4f} vs {gs['fit'][0]:.4f} cm/s (|d| "
          f"{abs(os_['fit'][0] - gs['fit'][0]):.4f}, limit 0.02)")
    # gliderflight's best held-out RMS: the lower of its steady and (when run) dynamic models.
    ref_name, ref = "steady", results["gf steady half"]["score"][0]
    if "gf dynamic half" in results and results["gf dynamic half"]["score"][0] < ref:
        ref_name, ref = "dynamic", results["gf dynamic half"]["score"][0]
    print(f"  held-out RMS: our best {b['score'][0]:.4f} cm/s vs gliderflight's best ({ref_name}) "
          f"{ref:.4f} cm/s ({100 * (1 - b['score'][0] / ref):.1f} % lower)")
    if "gf dynamic" in results:
        g, o = results["gf dynamic"], results["our dynamic"]
        print(f"  dynamic fit wall: gliderflight {g['wall']:.1f} s, sepiida {o['wall']:.3f} s "
              f"(ratio {g['wall'] / o['wall']:.0f}x; whole sepiida process {o['process']:.2f} s)")
    ok = (abs(os_["cd0"] - gs["cd0"]) < 0.002 and abs(os_["fit"][0] - gs["fit"][0]) < 0.02
          and b["score"][0] < ref)
    print("  all checks pass" if ok else "  A CHECK FAILED")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
