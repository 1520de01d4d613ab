#!/bin/bash
# One shard of a sweep per Slurm array task. Submit from the repository root:
#
#   sbatch --array=0-15 deploy/slurm/sweep-array.sh sweeps/fig15-monte-carlo.toml out/fig15-mc
#   sbatch --dependency=afterok:<array job id> deploy/slurm/merge.sh \
#          sweeps/fig15-monte-carlo.toml out/fig15-mc
#
# The array must start at 0 and be contiguous (--array=0-N-1): task i runs shard i/N, and
# `sepiida sweep merge` refuses the set if a shard is missing. Every task writes
# OUT/results-shard-i-of-N.parquet; OUT must be on a file system all nodes see.
#SBATCH --job-name=sepiida-sweep
#SBATCH --cpus-per-task=8
#SBATCH --mem-per-cpu=256M
#SBATCH --time=01:00:00
#SBATCH --output=sepiida-sweep-%A_%a.log
set -euo pipefail

spec=${1:?usage: sweep-array.sh SPEC OUT}
out=${2:?usage: sweep-array.sh SPEC OUT}
sepiida=${SEPIIDA:-sepiida}   # the sepiida binary (cargo install --path crates/sepiida)

index=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array=0-N)}
count=${SLURM_ARRAY_TASK_COUNT:?not a Slurm array task}
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ]; then
    echo "sweep-array.sh: the array must start at 0 (--array=0-$((count - 1)))" >&2
    exit 2
fi

exec "$sepiida" sweep "$spec" --shard "$index/$count" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$out"
