#!/usr/bin/env bash
# Writes a sharded render's outputs once every array task has succeeded:
#   sbatch --dependency=afterok:ARRAY_JOB_ID merge-render.sbatch FIRST_OUTPUT N
#SBATCH --job-name=slowlight-merge-render
#SBATCH --cpus-per-task=2
#SBATCH --output=slowlight-merge-render-%j.log
set -euo pipefail
SLOWLIGHT=${SLOWLIGHT:-slowlight}
first=$1 n=$2
shards=()
for ((k = 0; k < n; k++)); do shards+=("$first.shard-$k-of-$n"); done
exec "$SLOWLIGHT" merge "${shards[@]}"
