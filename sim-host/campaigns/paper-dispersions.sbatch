#!/usr/bin/env bash
# The shipped campaign as a Slurm job array: one shard per array task, then a merge.
#
#   sbatch --array=0-3 sim-host/campaigns/paper-dispersions.sbatch           # 4 shards
#   sbatch --dependency=afterok:JOBID --wrap \
#     'target/release/sim-host campaign merge results/campaign-shards/* --out results/campaign'
#
# Each task reads SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (sim-host does, when no
# --shard is given) and flies runs i with i mod COUNT = ID; the merge gives the same
# summary.json as the unsharded campaign, byte for byte (docs/CAMPAIGN.md).
#SBATCH --job-name=paper-dispersions
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
CONFIG=${CONFIG:-sim-host/campaigns/paper-dispersions.toml}
OUT=${OUT:-results/campaign-shards}
SIM=${SIM:-target/release/sim-host}
exec "$SIM" campaign --config "$CONFIG" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet \
  --out "$OUT/shard-${SLURM_ARRAY_TASK_ID}" ${RUNS:+--runs "$RUNS"}
