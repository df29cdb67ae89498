#!/usr/bin/env bash
# A longer fuzzing run of one target, on demand:
#   fuzz/run_long.sh TARGET [SECONDS] [LIBFUZZER_FLAGS...]
# TARGET is imu_csv, segments_csv, campaign_yaml, plan_yaml or truth_json;
# SECONDS defaults to 600. Builds build-fuzz when needed (scripts/fuzz
# installs the compiler). The inputs found are kept in
# build-fuzz/corpus/TARGET and grow run after run (the seeds in
# fuzz/corpus/TARGET are only read); findings go to build-fuzz/artifacts/.
# Replay one with: build-fuzz/TARGET_fuzz FILE
set -euo pipefail
cd "$(dirname "$0")/.."

usage="usage: fuzz/run_long.sh TARGET [SECONDS] [LIBFUZZER_FLAGS...]"
target=${1:?$usage}
seconds=${2:-600}
shift $(($# < 2 ? $# : 2))
if [ ! -d "fuzz/corpus/$target" ]; then
  echo "unknown target '$target'; one of: $(ls fuzz/corpus | tr '\n' ' ')" >&2
  exit 2
fi

[ -f build-fuzz/CMakeCache.txt ] || cmake -S fuzz -B build-fuzz -G Ninja
cmake --build build-fuzz --target "${target}_fuzz"
seeds=$(pwd)/fuzz/corpus/$target
# From build-fuzz/, where -jobs=N also leaves its fuzz-N.log files.
cd build-fuzz
mkdir -p "corpus/$target" artifacts
exec "./${target}_fuzz" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="artifacts/${target}_fuzz-" "$@" "corpus/$target" "$seeds"
