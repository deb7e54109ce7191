#!/bin/bash
# Runs one sweep spec on a Slurm cluster as a job array: task K of N runs the cases i with
# i mod N = K - 1 (`snwfc sweep --shard K/N`), every task in the same sweep folder on the
# shared file system; a dependent job joins them (`snwfc sweep merge`) into the table of the
# serial run (results.csv, results.parquet, groups.md, plots/). A task that fails or is
# preempted is resubmitted as it is: it runs only the cases its shard still misses.
#
#   SPEC=configs/sweeps/scc-models.toml OUT=/scratch/$USER/scc-models \
#     sbatch --array=1-12 scripts/slurm/sweep.sbatch
#   sbatch --dependency=afterok:<array job id> --wrap \
#     "snwfc sweep merge /scratch/$USER/scc-models"
#
# Environment: SPEC (the spec, required), OUT (the sweep folder, required), SNWFC_BIN (the
# binary; default `snwfc` on PATH). One case uses the task's cores (--cpus-per-task; the
# default SCC case of configs/scc-gpi.toml peaks near 0.5 GB).
#SBATCH --job-name=snwfc-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=snwfc-sweep-%A_%a.out
set -euo pipefail
: "${SPEC:?set SPEC to the sweep spec}"
: "${OUT:?set OUT to the sweep folder (on a shared file system)}"
: "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=1-N}"
BIN="${SNWFC_BIN:-snwfc}"
# Array indices from 1 (sbatch --array=1-N); SLURM_ARRAY_TASK_COUNT is N.
K=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-1} + 1 ))
N="${SLURM_ARRAY_TASK_COUNT}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
exec "$BIN" sweep --quiet --spec "$SPEC" --out "$OUT" --shard "$K/$N"
