#!/usr/bin/env bash
# Joins the N shards of MAP once every array task has succeeded:
#   sbatch --dependency=afterok:ARRAY_JOB_ID merge-maps.sbatch MAP N
# merge-maps verifies every shard and refuses a missing or foreign one.
#SBATCH --job-name=slowlight-merge
#SBATCH --cpus-per-task=2
#SBATCH --output=slowlight-merge-%j.log
set -euo pipefail
SLOWLIGHT=${SLOWLIGHT:-slowlight}
map=$1 n=$2
shards=()
for ((k = 0; k < n; k++)); do shards+=("$map.shard-$k-of-$n"); done
exec "$SLOWLIGHT" merge-maps --force -o "$map" "${shards[@]}"
