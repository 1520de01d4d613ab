"""What a Python call costs next to the CLI process, on equal work, measured side by side.

    python3 python/benches/call_overhead.py [--cli target/release/sepiida] [--repeat 7]

For each scenario: `sepiida simulate SCENARIO --no-plots` as a whole process (start-up,
parsing, the run, CSV and summary writing) against `sepiida.simulate(SCENARIO)` in this
process (the run, plus numpy arrays instead of files), interleaved so that both see the
same machine load; medians of `--repeat` runs. A 1 s scenario shows the fixed cost of a
call; the 500 s Fig. 15 staircase the cost with the work.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import sepiida

REPO = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=str(REPO / "target" / "release" / "sepiida"))
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        glide = (REPO / "scenarios" / "paper" / "glide-30deg.toml").read_text()
        short = Path(tmp) / "glide-1s.toml"
        short.write_text(glide.replace("duration_s = 300.0", "duration_s = 1.0"))
        cases = [("1 s glide (dopri5)", str(short)), ("Fig. 15, 500 s (RK4)", "fig15-pwm-staircase")]
        print(f"{'scenario':<24} {'CLI process':>12} {'Python call':>12} {'ratio':>7}")
        for label, scenario in cases:
            cli_t, py_t = [], []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                subprocess.run(
                    [args.cli, "simulate", scenario, "--no-plots", "--out", f"{tmp}/o"],
                    check=True, capture_output=True,
                )
                cli_t.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                sepiida.simulate(scenario)
                py_t.append(time.perf_counter() - t0)
            c, p = statistics.median(cli_t), statistics.median(py_t)
            print(f"{label:<24} {c * 1e3:>9.2f} ms {p * 1e3:>9.2f} ms {c / p:>6.1f}×")


if __name__ == "__main__":
    main()
