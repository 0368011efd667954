#!/usr/bin/env bash
# A sweep split into N shards run side by side with GNU parallel (Debian
# package `parallel`), then merged into one table and its plots:
#
#   scripts/sweep-shards.sh N OUT SWEEP_ARGS...
#   scripts/sweep-shards.sh 4 /tmp/kv --scenario assets/curved-r300.toml \
#       --vary sleeper.k_v=20e6:60e6:10e6 --vary mu=0.2,0.4
#
# Each shard is `railmodes sweep SWEEP_ARGS --out OUT --shard K/N --quiet`
# (a shard takes whole normal-mode groups, so no analysis runs twice); the
# merge writes OUT/modes.csv and the plots into OUT. RAILMODES names the
# binary (default: target/release/railmodes if built, else railmodes on PATH);
# JOBS the shards run at once (default: N). `merge` takes --band and --name
# for the plots' labels: pass them in MERGE_ARGS.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 N OUT SWEEP_ARGS... (see the script's header)" >&2
  exit 2
fi
n=$1 out=$2
shift 2
case "$n" in '' | *[!0-9]* | 0) echo "$0: N must be a positive integer, got '$n'" >&2; exit 2 ;; esac
command -v parallel >/dev/null 2>&1 || { echo "$0: GNU parallel is missing (Debian: apt-get install parallel)" >&2; exit 2; }
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${RAILMODES:-}"
if [ -z "$bin" ]; then
  if [ -x "$here/target/release/railmodes" ]; then bin="$here/target/release/railmodes"; else bin=railmodes; fi
fi
mkdir -p "$out"
# --halt now,fail=1: the first failing shard stops the others and the script.
seq 1 "$n" | parallel --will-cite --halt now,fail=1 -j "${JOBS:-$n}" \
  "$bin" sweep "$@" --out "$out" --shard "{}/$n" --quiet
shards=()
for k in $(seq 1 "$n"); do shards+=("$out/modes-shard-$k-of-$n.csv"); done
# shellcheck disable=SC2086 # MERGE_ARGS is a list of words on purpose
"$bin" merge "${shards[@]}" --out "$out/modes.csv" --plots "$out" ${MERGE_ARGS:-}
