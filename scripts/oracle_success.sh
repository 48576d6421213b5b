#!/usr/bin/env bash
# Success rate of a policy over seeds: scripts/oracle_success.sh [FIRST] [LAST] [POLICY] [TASK]
# Runs episodes two at a time (the machines have 2 cores) into a temporary folder and prints
# one line per seed and the total. Videos are off to keep it quick.
set -euo pipefail
first=${1:-0}; last=${2:-99}; policy=${3:-scripted}; task=${4:-arrange_t_shape}
bin=${GPTPOLICY_BIN:-build/bin/gptpolicy}
out=$(mktemp -d)
seq "$first" "$last" | xargs -P 2 -I{} sh -c \
  "$bin run --task $task --seed {} --policy $policy --video-fps 0 --out $out/seed-{} > $out/seed-{}.log 2>/dev/null; echo {} \$(grep '^outcome' $out/seed-{}.log)"
ok=$(grep -l '^outcome: success' "$out"/seed-*.log | wc -l)
total=$((last - first + 1))
echo "success: $ok of $total seeds ($task, $policy)"
rm -rf "$out"
