#!/usr/bin/env bash
# Peak memory of `simucal calibrate` on long logs (issue 17, "Long logs"):
# for each length (hours) a simulated campaign of one run at 1 kHz (the
# default plan, 21 statics stretched to fill the length; a temp_c column),
# then calibrate on it, its peak resident memory (ru_maxrss of the child,
# by /usr/bin/time) and wall time. The campaign is deleted after each length
# (8 h at 1 kHz is 29 M samples, about 4.4 GB of text).
#
#   bench/long_log_memory.sh SIMUCAL [HOURS ...]            (default: 1 8)
#   BENCH_DIR=/tmp/x CALIBRATE_ARGS="--stream_min_mb -1" bench/long_log_memory.sh ...
#
# CALIBRATE_ARGS: extra calibrate flags of SIMUCAL (--stream_min_mb -1
# reads the log into memory, the route before streaming); SIMUCAL_BEFORE: a
# second binary also run on each log (e.g. main's), its line marked
# "before", without CALIBRATE_ARGS.
set -euo pipefail
simucal=${1:?usage: $0 SIMUCAL [HOURS ...]}
shift
hours=("$@")
[ ${#hours[@]} -gt 0 ] || hours=(1 8)
dir=${BENCH_DIR:-/tmp/simucal_long_log_bench}
rate_hz=1000
printf '%-6s %-8s %12s %10s %14s %10s %s\n' route hours samples text_MB peak_rss_MB wall_s binary
for h in "${hours[@]}"; do
  # The default plan's span: 21 statics of static_s plus 311 s of turns,
  # moves and pads.
  static_s=$(awk -v h="$h" 'BEGIN { printf "%.0f", (h * 3600 - 311) / 21 }')
  rm -rf "$dir"
  "$simucal" simulate --out "$dir" --rate_hz "$rate_hz" --static_s "$static_s" --temperatures_c 25 --seed 1 \
    > "$dir.simulate.txt" 2>&1
  samples=$(($(wc -l < "$dir/run01/imu.csv") - 1))
  text_mb=$(($(stat -c %s "$dir/run01/imu.csv") / 1000000))
  run() {  # route binary [calibrate flags]
    /usr/bin/time -f '%M %e' -o "$dir.time" "$2" calibrate --quiet --campaign "$dir" --out "$dir.REPORT.json" \
      ${3:-} > "$dir.calibrate.txt" 2>&1 || { cat "$dir.calibrate.txt" >&2; exit 1; }
    read -r rss_kb wall_s < "$dir.time"
    printf '%-6s %-8s %12d %10d %14.1f %10s %s\n' "$1" "$h" "$samples" "$text_mb" \
      "$(awk -v k="$rss_kb" 'BEGIN { print k / 1024 }')" "$wall_s" "$2 ${3:-}"
  }
  [ -z "${SIMUCAL_BEFORE:-}" ] || run before "$SIMUCAL_BEFORE"
  run after "$simucal" "${CALIBRATE_ARGS:-}"
  rm -rf "$dir" "$dir.time" "$dir.REPORT.json" "$dir.calibrate.txt" "$dir.simulate.txt"
done
