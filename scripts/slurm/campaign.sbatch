#!/usr/bin/env bash
# A campaign as a Slurm job array: one shard per array task, each its own campaign directory.
#   sbatch --array=0-3 scripts/slurm/campaign.sbatch PLAN.json CAMPAIGN_DIR [eval options...]
# then, when every task has finished:
#   build/bin/gptpolicy eval merge CAMPAIGN_DIR/shard-* --out CAMPAIGN_DIR/merged
#   build/bin/gptpolicy report CAMPAIGN_DIR/merged
# A task that was stopped (preempted, timed out) is resubmitted with the same array index and
# continues its shard with --resume: finished trials are kept. GPTPOLICY_BIN overrides the binary.
#SBATCH --job-name=gptpolicy-eval
#SBATCH --cpus-per-task=2
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
plan=${1:?usage: campaign.sbatch PLAN.json CAMPAIGN_DIR [eval options...]}
dir=${2:?usage: campaign.sbatch PLAN.json CAMPAIGN_DIR [eval options...]}
shift 2
bin=${GPTPOLICY_BIN:-build/bin/gptpolicy}
index=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array)}
out="$dir/shard-$index"
resume=()
[ -f "$out/ledger.sqlite" ] && resume=(--resume)
exec "$bin" eval "$plan" --out "$out" --shard auto --workers "${SLURM_CPUS_PER_TASK:-1}" \
  "${resume[@]}" "$@"
