#!/usr/bin/env bash
# One shard of a photon map per array task:
#   sbatch --array=0-$((N-1)) mkpmap-array.sbatch MAP COUNT C SCENE...
# Task K of N runs `slowlight mkpmap -apt MAP COUNT C --shard K/N SCENE...`
# and writes MAP.shard-K-of-N. Shards depend only on their index, so a
# failed task is simply rerun (sbatch --array=K ...) and completes the set.
#SBATCH --job-name=slowlight-mkpmap
#SBATCH --cpus-per-task=2
#SBATCH --output=slowlight-mkpmap-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-(N-1)}"
: "${SLURM_ARRAY_TASK_COUNT:?submit with sbatch --array=0-(N-1)}"
SLOWLIGHT=${SLOWLIGHT:-slowlight}
map=$1 count=$2 c=$3
shift 3
exec "$SLOWLIGHT" --threads "${SLURM_CPUS_PER_TASK:-2}" mkpmap -fo+ -apt "$map" "$count" "$c" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" "$@"
