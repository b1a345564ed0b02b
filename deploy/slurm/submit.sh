#!/usr/bin/env bash
# Submits an N-shard photon map and its merge, which waits for all shards:
#   deploy/slurm/submit.sh N MAP COUNT C SCENE...
# Prints the merge job's id. Set SLOWLIGHT to the binary's path if it is
# not on the compute nodes' PATH; run from a directory all nodes share.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
n=$1 map=$2
shift
array=$(sbatch --parsable --export=ALL --array=0-$((n - 1)) "$here/mkpmap-array.sbatch" "$@")
sbatch --parsable --export=ALL --dependency=afterok:"${array%%;*}" "$here/merge-maps.sbatch" "$map" "$n"
