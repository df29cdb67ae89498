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
#   THERMAL_DEGREE=1 bench/long_log_memory.sh SIMUCAL 1 8   (a thermal ramp, below)
#
# THERMAL_DEGREE: the run is a navigation-grade unit (--preset nav) ramping
# from -40 to +60 degC over the log (--ramp_c_per_min 100 / minutes), and
# calibrate fits its thermal model (--thermal_degree THERMAL_DEGREE, the
# joint thermal route: the run drifts); the line's route reads "thermal".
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
printf '%-7s %-8s %12s %10s %14s %10s %-8s %s\n' route hours samples text_MB peak_rss_MB wall_s verdict binary
for h in "${hours[@]}"; do
  # The default plan's span: 21 statics of static_s plus 311 s of turns,
  # moves and pads.
  static_s=$(awk -v h="$h" 'BEGIN { printf "%.0f", (h * 3600 - 311) / 21 }')
  rm -rf "$dir"
  thermal_sim=(--temperatures_c 25)
  thermal_cal=
  if [ -n "${THERMAL_DEGREE:-}" ]; then
    thermal_sim=(--preset nav --temperatures_c -40
      --ramp_c_per_min "$(awk -v h="$h" 'BEGIN { printf "%.6g", 100 / (h * 60) }')")
    thermal_cal="--thermal_degree $THERMAL_DEGREE"
  fi
  "$simucal" simulate --out "$dir" --rate_hz "$rate_hz" --static_s "$static_s" "${thermal_sim[@]}" --seed 1 \
    > "$dir.simulate.txt" 2>&1 || { cat "$dir.simulate.txt" >&2; exit 1; }
  samples=$(($(wc -l < "$dir/run01/imu.csv") - 1))
  text_mb=$(($(stat -c %s "$dir/run01/imu.csv") / 1000000))
  run() {  # route binary [calibrate flags]
    rm -f "$dir.REPORT.json"
    # A failed verdict exits non-zero with its REPORT.json written: measured all the same.
    /usr/bin/time -f '%M %e' -o "$dir.time" "$2" calibrate --quiet --campaign "$dir" --out "$dir.REPORT.json" \
      ${3:-} > "$dir.calibrate.txt" 2>&1 || [ -s "$dir.REPORT.json" ] || { cat "$dir.calibrate.txt" >&2; exit 1; }
    read -r rss_kb wall_s < <(tail -n 1 "$dir.time")
    verdict=$(grep -m 1 '^  "verdict"' "$dir.REPORT.json" | sed 's/.*"\([a-z]*\)",*$/\1/')
    printf '%-7s %-8s %12d %10d %14.1f %10s %-8s %s\n' "$1" "$h" "$samples" "$text_mb" \
      "$(awk -v k="$rss_kb" 'BEGIN { print k / 1024 }')" "$wall_s" "$verdict" "$2 ${3:-}"
  }
  [ -z "${SIMUCAL_BEFORE:-}" ] || run before "$SIMUCAL_BEFORE" "$thermal_cal"
  run "$([ -n "$thermal_cal" ] && echo thermal || echo after)" "$simucal" "${CALIBRATE_ARGS:-} $thermal_cal"
  rm -rf "$dir" "$dir.time" "$dir.REPORT.json" "$dir.calibrate.txt" "$dir.simulate.txt"
done
