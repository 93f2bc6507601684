#!/usr/bin/env bash
# One machine of a CI matrix: bakes its shard of a batch, sharing stages with the other machines
# through the build farm's HTTP cache, and writes its report for the merge step.
#
#   ci-shard.sh K N MODELS_DIR OUT_DIR     # K from 1 to N, e.g. a matrix index
#   ci-shard.sh merge OUT_DIR              # after all shards: OUT_DIR/report.json for the batch
#
# Environment (all optional): SKETCH_BAKE (the binary, default `sketch-bake` on PATH),
# BAKE_CONFIG (a parameter file), SKETCH_BAKE_REMOTE_CACHE (the cache URL) and
# SKETCH_BAKE_REMOTE_HEADERS (`Authorization: ...` lines, from the CI's secret store).
set -euo pipefail
bake=${SKETCH_BAKE:-sketch-bake}

if [ "${1:-}" = merge ]; then
  out=$2
  # Each shard's artefacts (its models and report) are assumed copied into OUT_DIR.
  "$bake" merge-reports "$out"/report-*-of-*.json -o "$out/report.json"
  exit
fi

k=$1 n=$2 models=$3 out=$4
config=()
[ -n "${BAKE_CONFIG:-}" ] && config=(-c "$BAKE_CONFIG")
mkdir -p "$out"
"$bake" "$models" -o "$out" "${config[@]}" --shard "$k/$n" --report "$out/report-$k-of-$n.json"
