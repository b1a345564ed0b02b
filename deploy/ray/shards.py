"""Runs the shards of a slowlight photon map as Ray tasks, then the merge.

    python deploy/ray/shards.py --shards 4 -- cornell.tpm 400k 2.99792458e11 cornell.rad

Each task calls the CLI (`slowlight mkpmap ... --shard K/N`) in the working
directory, which every node must share; the merge (`slowlight merge-maps`)
runs once every shard has finished, as a task that depends on them. Ray is
only the scheduler: the bytes are those of one `slowlight mkpmap` process.
`ray.init()` starts a local cluster unless RAY_ADDRESS names one.
"""

import argparse
import os
import subprocess

import ray


def slowlight():
    return os.environ.get("SLOWLIGHT", "slowlight")


@ray.remote(num_cpus=1)
def mkpmap_shard(k, n, args, cwd, threads):
    cmd = [slowlight(), "--threads", str(threads), "mkpmap", "-fo+", "-apt", *args[:3],
           "--shard", f"{k}/{n}", *args[3:]]
    subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, text=True)
    return f"{args[0]}.shard-{k}-of-{n}"


@ray.remote(num_cpus=1)
def merge_maps(output, cwd, *shards):
    cmd = [slowlight(), "merge-maps", "--force", "-o", output, *shards]
    subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, text=True)
    return output


def run(n, args, cwd, threads=1):
    """Traces `n` shards of `mkpmap -apt MAP COUNT C SCENE...` (args) and joins them; returns the map's path."""
    shards = [mkpmap_shard.remote(k, n, args, cwd, threads) for k in range(n)]
    return os.path.join(cwd, ray.get(merge_maps.remote(args[0], cwd, *shards)))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--shards", type=int, required=True)
    p.add_argument("--threads", type=int, default=1, help="threads per shard task")
    p.add_argument("args", nargs="+", help="MAP COUNT C SCENE... as after mkpmap -apt")
    a = p.parse_args()
    ray.init()
    print(run(a.shards, a.args, os.getcwd(), a.threads))


if __name__ == "__main__":
    main()
