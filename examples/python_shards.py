"""Scaling out from Python: the shards of one run as parallel tasks, then merged.

    python examples/python_shards.py [TRIALS] [WORKERS]

Uses `concurrent.futures.ProcessPoolExecutor` from the standard library: no cluster and
nothing to install, and each task is a whole process, so shards never share an interpreter.
Each shard runs `threads=1` (the workers are the parallelism). Ray (`ray.remote`) or Dask
(`client.submit`) work the same way: submit `run_shard(i)` for every i on any machine that
sees the scene files and a shared folder, then `gh.merge` the folders; the merged
trials.csv has the bytes of the unsharded run, whatever the order shards finish in.
"""

import sys
from concurrent.futures import ProcessPoolExecutor

import grasp_harness as gh

SCENE = "scenes/default.toml"
TRIALS = int(sys.argv[1]) if len(sys.argv) > 1 else 40
WORKERS = int(sys.argv[2]) if len(sys.argv) > 2 else 2


def run_shard(i: int) -> str:
    """Shard i of WORKERS: trials [i*T/N, (i+1)*T/N) in their own folder."""
    r = gh.run(SCENE, trials=TRIALS, shard=f"{i}/{WORKERS}", threads=1,
               out=f"results/py-shards/shard{i}", force=True, progress=False)
    return str(r.folder)


if __name__ == "__main__":
    with ProcessPoolExecutor(max_workers=WORKERS) as pool:
        folders = list(pool.map(run_shard, range(WORKERS)))
    merged = gh.merge("results/py-shards/merged", folders, force=True)
    print(f"{merged.summary['successes']}/{merged.summary['trials']} successes, "
          f"Wilson 95 % {merged.wilson95}")
    print(merged.trials.outcome.value_counts())
