#!/bin/bash
# Join the shards of a finished sweep-array.sh run into OUT/results.parquet (the same bytes
# as one run of the whole sweep), OUT/summary.md and OUT/plots/. Submit after the array:
#
#   sbatch --dependency=afterok:<array job id> deploy/slurm/merge.sh SPEC OUT
#SBATCH --job-name=sepiida-sweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:20:00
#SBATCH --output=sepiida-sweep-merge-%j.log
set -euo pipefail

spec=${1:?usage: merge.sh SPEC OUT}
out=${2:?usage: merge.sh SPEC OUT}
sepiida=${SEPIIDA:-sepiida}

shopt -s nullglob
shards=("$out"/results-shard-*-of-*.parquet)
if [ ${#shards[@]} -eq 0 ]; then
    echo "merge.sh: no $out/results-shard-*-of-*.parquet to merge" >&2
    exit 2
fi
exec "$sepiida" sweep merge "$spec" "${shards[@]}" --out "$out"
