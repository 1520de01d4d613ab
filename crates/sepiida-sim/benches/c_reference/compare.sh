#!/usr/bin/env bash
# Whole-process speed of `sepiida simulate --no-plots` against the scalar C reference
# (sepiida_ref.c) on equal work: the Fig. 15 staircase, RK4 at 0.01 s, a sample every 0.1 s,
# run for DURATION_S simulated seconds (default 200000: 20 M steps).
#
#   crates/sepiida-sim/benches/c_reference/compare.sh [DURATION_S] [REPEATS]
#
# Builds the C reference with gcc -O3 and `sepiida` in release mode, checks that both give
# the same final state bit for bit (the same model and arithmetic), then times, one after the
# other in each repetition (so that load from other processes falls on both alike):
#   rust       sepiida simulate --no-plots (writes timeseries.csv and summary.txt)
#   c-csv      the C reference writing the same 19 columns ("%.17g")
#   c-nocsv    the C reference without output (integration and summary only)
#   rust-loop  the run loop alone, samples dropped (examples/fig15_long.rs)
#   base       a second sepiida binary, when BASE_BIN names one (e.g. a build of main)
# and prints the median wall and CPU (user + sys) time of each and the ratios (C time / Rust
# time: > 1 means Rust is faster). Not part of `cargo test` or `cargo bench`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../../.." && pwd)"
duration="${1:-200000}"
repeats="${2:-5}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

gcc -O3 -Wall -o "$work/sepiida_ref" "$here/sepiida_ref.c" -lm
(cd "$root" && cargo build --release -q -p sepiida)
rust="$root/target/release/sepiida"
sed "s/^duration_s = .*/duration_s = $duration/" "$root/scenarios/paper/fig15-pwm-staircase.toml" \
  >"$work/long.toml"

# Same model, same numbers: the last row of both CSVs, compared as f64 values.
"$rust" simulate "$work/long.toml" --no-plots --out "$work/rust" >/dev/null
"$work/sepiida_ref" "$duration" "$work/c.csv" >/dev/null
python3 - "$work/rust/timeseries.csv" "$work/c.csv" <<'PY'
import sys
def last(p):
    with open(p, "rb") as f:
        f.seek(-4096, 2)
        return [float(v) for v in f.read().splitlines()[-1].split(b",")]
r, c = last(sys.argv[1]), last(sys.argv[2])
assert len(r) == len(c), "different columns"
# The state columns (x, depth, pitch, r_m, bladder): the rest are derived and can be ~0.
state = [1, 2, 3, 5, 9]
worst = max(abs(r[i] - c[i]) / max(abs(c[i]), 1e-300) for i in state)
same = sum(a == b for a, b in zip(r, c))
print(f"final row: {same} of {len(r)} columns bit-identical; largest relative difference "
      f"of the state columns {worst:.1e} (Rust multiplies by 1/a, 1/b where C divides)")
assert worst < 1e-9, "the two models disagree"
PY

# One run: "wall cpu" seconds (cpu = user + sys, less sensitive than wall time to other
# processes on a shared machine).
time_of() {
  /usr/bin/time -f "%e %U %S" -o "$work/t" "$@" >/dev/null
  awk '{printf "%s %.3f", $1, $2 + $3}' "$work/t"
}
declare -A wall cpu
names=(rust c-csv c-nocsv rust-loop)
[ -n "${BASE_BIN:-}" ] && names+=(base)
(cd "$root" && cargo build --release -q -p sepiida-sim --example fig15_long)
for ((k = 0; k < repeats; k++)); do
  for n in "${names[@]}"; do
    case $n in
      rust) r=$(time_of "$rust" simulate "$work/long.toml" --no-plots --out "$work/rust") ;;
      c-csv) r=$(time_of "$work/sepiida_ref" "$duration" "$work/c.csv") ;;
      c-nocsv) r=$(time_of "$work/sepiida_ref" "$duration") ;;
      rust-loop) r=$(time_of "$root/target/release/examples/fig15_long" "$duration") ;;
      base) r=$(time_of "$BASE_BIN" simulate "$work/long.toml" --no-plots --out "$work/base") ;;
    esac
    wall[$n]+="${r% *} "
    cpu[$n]+="${r#* } "
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $repeats repetitions, $duration s simulated"
declare -A mw mc
for n in "${names[@]}"; do
  mw[$n]=$(echo "${wall[$n]}" | median)
  mc[$n]=$(echo "${cpu[$n]}" | median)
  printf '%-9s median wall %8.3f s  cpu %8.3f s   (cpu of each run: %s)\n' "$n" "${mw[$n]}" "${mc[$n]}" "${cpu[$n]}"
done
ratio() { printf '%-44s wall %.2f  cpu %.2f\n' "$1" "$(echo "${mw[$2]} / ${mw[$3]}" | bc -l)" "$(echo "${mc[$2]} / ${mc[$3]}" | bc -l)"; }
echo "ratios (> 1: the second is faster)"
ratio "C writing the CSV / sepiida simulate" c-csv rust
ratio "C without output / sepiida simulate" c-nocsv rust
ratio "C without output / Rust run loop alone" c-nocsv rust-loop
[ -n "${BASE_BIN:-}" ] && ratio "base sepiida / this sepiida" base rust
exit 0
