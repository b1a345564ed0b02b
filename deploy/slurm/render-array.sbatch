#!/usr/bin/env bash
# One shard of a frame or cube per array task:
#   sbatch --array=0-$((N-1)) render-array.sbatch MAP SCENE... -vf VIEW -o OUT...
# Task K of N runs `slowlight render ARGS... --shard K/N`, which writes
# FIRST_OUTPUT.shard-K-of-N (its rows); merge-render.sbatch writes the outputs.
#SBATCH --job-name=slowlight-render
#SBATCH --cpus-per-task=2
#SBATCH --output=slowlight-render-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-(N-1)}"
: "${SLURM_ARRAY_TASK_COUNT:?submit with sbatch --array=0-(N-1)}"
SLOWLIGHT=${SLOWLIGHT:-slowlight}
exec "$SLOWLIGHT" --threads "${SLURM_CPUS_PER_TASK:-2}" render "$@" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
