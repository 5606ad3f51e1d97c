#!/usr/bin/env bash
# A sweep split into N shards run by GNU parallel (on this machine, or on others with
# `parallel -S host1,host2 …` and a shared directory), then merged into exactly the files
# one run writes. The one-liner at its heart is
#
#   parallel tomteach sim fig2a --jobs 1 --quiet --shard {}/4 --out shard{} ::: 1 2 3 4 \
#     && tomteach sim merge shard1 shard2 shard3 shard4 --out fig2a
#
#   examples/parallel-sweep.sh fig2a results/fig2a 4 --trials 8
#
# Arguments: EXPERIMENT OUT SHARDS [further `sim` flags, the same for every shard].
# The shard directories are OUT-shard1 … OUT-shardN. TOMTEACH names the binary (default
# tomteach on PATH). A shard that fails stops the merge (parallel exits non-zero); running
# the script again resumes the shards' missing runs.
set -euo pipefail

if [ $# -lt 3 ]; then
  echo "usage: $0 EXPERIMENT OUT SHARDS [sim flags…]" >&2
  exit 2
fi
experiment=$1 out=$2 shards=$3
shift 3
tomteach=${TOMTEACH:-tomteach}

shard_dirs=()
for k in $(seq 1 "$shards"); do shard_dirs+=("$out-shard$k"); done

parallel -q --halt now,fail=1 \
  "$tomteach" sim "$experiment" "$@" --jobs 1 --quiet \
  --shard "{}/$shards" --out "$out-shard{}" ::: $(seq 1 "$shards")
"$tomteach" sim merge "${shard_dirs[@]}" --out "$out"
