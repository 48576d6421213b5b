#!/usr/bin/env bash
# Scripted-oracle success per task (issue 11):
#   scripts/oracle_success.sh [--robot R] [--seeds N] [TASK...]
# For every task with an oracle in the robot's scene (`gptpolicy tasks --json`: the tabletop's,
# or the room's for --robot kino; or the TASKs named), runs the scripted
# policy on seeds 0..N-1 (default 20) one after another, then noop on the same seeds, and prints
# per task: successes/N, rate, median decisions, median real-time factor (sim_time_s /
# elapsed_s from status.json) and noop's successes. Exit 1 when a task is below 90 % or noop
# succeeds on any seed; 2 on a usage error. Needs jq. Videos are off to keep it quick.
set -euo pipefail
bin=${GPTPOLICY_BIN:-build/bin/gptpolicy}
robot=yam
seeds=20
tasks=()
while [ $# -gt 0 ]; do
  case "$1" in
    --robot) robot=${2:?--robot needs a value}; shift 2 ;;
    --seeds) seeds=${2:?--seeds needs a value}; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    -*) echo "oracle_success.sh: unknown option $1" >&2; exit 2 ;;
    *) tasks+=("$1"); shift ;;
  esac
done
[[ "$seeds" =~ ^[1-9][0-9]*$ ]] || { echo "oracle_success.sh: --seeds must be a positive integer" >&2; exit 2; }
command -v jq >/dev/null || { echo "oracle_success.sh: needs jq (make deps)" >&2; exit 2; }

all=$("$bin" tasks --json)
if [ ${#tasks[@]} -eq 0 ]; then
  # The robot's scene decides the tasks: the mobile kino profiles run the room's, others the
  # tabletop's.
  case "$robot" in kino*) scene=room ;; *) scene=tabletop ;; esac
  mapfile -t tasks < <(jq -r --arg s "$scene" '.[] | select(.oracle == true and (.scene // "tabletop") == $s) | .id' <<<"$all")
else
  for t in "${tasks[@]}"; do
    jq -e --arg t "$t" 'any(.[]; .id == $t and .oracle == true)' <<<"$all" >/dev/null ||
      { echo "oracle_success.sh: $t is not a task with a scripted oracle" >&2; exit 2; }
  done
fi

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
median() { sort -g | awk '{v[NR]=$1} END {if (NR==0) {print "nan"} else if (NR%2) {print v[(NR+1)/2]} else {print (v[NR/2]+v[NR/2+1])/2}}'; }

status=0
printf '%-24s %-8s %8s %6s %10s %10s %6s\n' task robot success rate decisions rtf noop
for task in "${tasks[@]}"; do
  ok=0; noop_ok=0
  : >"$out/decisions"; : >"$out/rtf"
  for ((s = 0; s < seeds; s++)); do
    for policy in scripted noop; do
      dir="$out/$task-$policy-$s"
      if ! "$bin" run --task "$task" --seed "$s" --robot "$robot" --context none --policy "$policy" \
          --video-fps 0 --out "$dir" >"$dir.log" 2>&1; then
        echo "oracle_success.sh: $task seed $s $policy: the run failed:" >&2; tail -3 "$dir.log" >&2
        status=1; continue
      fi
      outcome=$(jq -r '.outcome' "$dir/status.json")
      if [ "$policy" = scripted ]; then
        [ "$outcome" = success ] && ok=$((ok + 1))
        jq -r '.decisions' "$dir/status.json" >>"$out/decisions"
        jq -r 'if .elapsed_s > 0 then .sim_time_s / .elapsed_s else empty end' "$dir/status.json" >>"$out/rtf"
      else
        [ "$outcome" = success ] && noop_ok=$((noop_ok + 1))
      fi
      rm -rf "$dir"
    done
  done
  rate=$(awk -v a="$ok" -v n="$seeds" 'BEGIN {printf "%.0f%%", 100 * a / n}')
  printf '%-24s %-8s %8s %6s %10s %10.2f %6s\n' "$task" "$robot" "$ok/$seeds" "$rate" \
    "$(median <"$out/decisions")" "$(median <"$out/rtf")" "$noop_ok/$seeds"
  if [ $((100 * ok)) -lt $((90 * seeds)) ]; then
    echo "oracle_success.sh: $task: the oracle succeeds on fewer than 90 % of the seeds" >&2; status=1
  fi
  if [ "$noop_ok" -ne 0 ]; then
    echo "oracle_success.sh: $task: noop succeeds on $noop_ok seed(s): the check is vacuous" >&2; status=1
  fi
done
exit $status
