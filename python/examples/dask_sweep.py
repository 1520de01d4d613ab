"""Spread a Sepiida sweep over a Dask cluster, one shard per task, and check that the joined
result is the result of one run of the whole sweep in this process.

    python3 python/examples/dask_sweep.py                       # LocalCluster, 2 workers
    python3 python/examples/dask_sweep.py sweeps/fig15-monte-carlo.toml --shards 64
    python3 python/examples/dask_sweep.py --scheduler tcp://head:8786   # a running cluster

Dask is the engine: it places the tasks on workers, retries a task whose worker died, and
hands the results back. Each task is `sepiida.sweep(..., shard=(i, n))`, the same
deterministic slice that `sepiida sweep --shard i/n` runs, so a member's result never
depends on which worker ran it or how many shards there are. Two ways back:

- in memory: each task returns its rows (a SweepResult, a few numpy arrays) and
  `SweepResult.concat` joins them in member order — works where workers share no disk
  (Kubernetes);
- as files: with `--shared-dir DIR` (a folder every worker can write, e.g. on a cluster's
  shared file system) each task also writes its shard's Parquet file and `merge_sweep` joins
  them into the file one `sepiida sweep` run would have written, byte for byte.

The same code runs on other clusters by changing only how the cluster is made:

    from dask_jobqueue import SLURMCluster           # pip install dask-jobqueue
    cluster = SLURMCluster(cores=8, processes=1, memory="8GB", walltime="01:00:00")
    cluster.scale(jobs=16)                           # 16 Slurm jobs, one worker each
    # and run each shard with threads=8 (--threads 8): one task uses a job's cores

    from dask_kubernetes.operator import KubeCluster # pip install dask-kubernetes
    cluster = KubeCluster(name="sepiida", image="<an image with `pip install ./python`>")
    cluster.scale(16)

then `Client(cluster)` as below. The spec is sent to the workers as text, so they need the
`sepiida` package but no copy of the spec; a spec that names vehicle or scenario files by
path needs those files at the same paths on every worker (`--base-dir`).
"""

from __future__ import annotations

import argparse
import filecmp
import sys
import tempfile
import time
from pathlib import Path
from typing import Optional, Tuple

from dask.distributed import Client, LocalCluster, as_completed

import sepiida

HERE = Path(__file__).resolve().parent
DEFAULT_SPEC = HERE / "fig15-drag-small.toml"


def run_shard(
    spec_text: str,
    base_dir: str,
    index: int,
    count: int,
    threads: int,
    shared_dir: Optional[str],
) -> Tuple[sepiida.SweepResult, Optional[str]]:
    """One Dask task: shard `index` of `count`, on `threads` threads of its worker."""
    out = None
    if shared_dir is not None:
        out = str(Path(shared_dir) / f"shard-{index:05d}-of-{count:05d}.parquet")
    rows = sepiida.sweep(
        spec_toml=spec_text,
        base_dir=base_dir,
        shard=(index, count),
        threads=threads,
        out=out,
    )
    return rows, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", nargs="?", default=str(DEFAULT_SPEC), help="sweep spec (TOML)")
    ap.add_argument("--shards", type=int, default=8, help="tasks to cut the sweep into")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    ap.add_argument("--threads", type=int, default=1, help="threads per task")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (no LocalCluster)")
    ap.add_argument("--base-dir", help="folder the spec's relative paths resolve against "
                    "on the workers (default: the spec's folder)")
    ap.add_argument("--shared-dir", help="folder all workers can write: also write and "
                    "merge Parquet shard files (default with a LocalCluster: a temporary one)")
    args = ap.parse_args()

    spec_path = Path(args.spec).resolve()
    spec_text = spec_path.read_text()
    base_dir = args.base_dir or str(spec_path.parent)

    with tempfile.TemporaryDirectory(prefix="sepiida-dask-") as tmp:
        shared_dir = args.shared_dir
        if shared_dir is None and args.scheduler is None:
            shared_dir = tmp  # a LocalCluster's workers share this machine's disk
        if args.scheduler:
            client, cluster = Client(args.scheduler), None
        else:
            cluster = LocalCluster(
                n_workers=args.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            client = Client(cluster)
        try:
            started = time.perf_counter()
            futures = [
                client.submit(
                    run_shard, spec_text, base_dir, i, args.shards, args.threads, shared_dir,
                    pure=False,
                )
                for i in range(args.shards)
            ]
            parts, files = [], []
            for done, (rows, path) in as_completed(futures, with_results=True):
                parts.append(rows)
                files.append(path)
                print(f"  shard done: {len(rows)} members ({len(parts)}/{args.shards})")
            distributed = sepiida.SweepResult.concat(parts)
            dask_s = time.perf_counter() - started
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

        # The reference: the whole sweep in this process, on one thread.
        started = time.perf_counter()
        local_file = Path(tmp) / "local.parquet"
        local = sepiida.sweep(spec_toml=spec_text, base_dir=base_dir, threads=1,
                              out=local_file)
        local_s = time.perf_counter() - started

        print(f"sweep {distributed.name}: {len(distributed)} members, "
              f"{len(distributed.failed())} failed; {args.shards} shards on Dask "
              f"{dask_s:.2f} s, one local thread {local_s:.2f} s")
        ok = True
        if not distributed.equals(local):
            print("MISMATCH: the rows gathered from Dask differ from the local run")
            ok = False
        else:
            print("the rows gathered from Dask equal the local run, bit for bit")
        if shared_dir is not None:
            merged = Path(tmp) / "merged.parquet"
            n = sepiida.merge_sweep(sorted(files), merged, spec_toml=spec_text,
                                    base_dir=base_dir)
            if n != local.members or not filecmp.cmp(merged, local_file, shallow=False):
                print("MISMATCH: the merged shard files differ from the local run's file")
                ok = False
            else:
                print(f"the {args.shards} shard files merge into the local run's Parquet "
                      "file, byte for byte")
        for member, error in distributed.failed()[:5]:
            print(f"  member {member} failed: {error}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
