#!/usr/bin/env bash
# The default demonstration until the episode runner lands: the protocol on sample model replies.
set -euo pipefail
bin=${1:-build/bin/gptpolicy}
here=$(cd "$(dirname "$0")/.." && pwd)
echo "gptpolicy protocol demo: each sample reply, then what the host makes of it"
for f in "$here"/assets/samples/replies/*.txt; do
  echo
  echo "== $(basename "$f")"
  sed 's/^/  reply> /' "$f"
  if out=$("$bin" protocol validate < "$f"); then
    echo "  accepted: $out"
  else
    echo "  refused:  $out"
  fi
done
