#!/usr/bin/env bash
# A Slurm job array over campaign folders: task i calibrates line i of
# CAMPAIGNS_TXT (one campaign folder a line) with the same per-campaign step
# as scripts/batch (OUT_DIR/NAME/REPORT.json and calibrate.log). Submit from
# the simucal folder:
#
#   find /archive -name campaign.yaml -printf '%h\n' | sort > campaigns.txt
#   sbatch --array=1-$(wc -l < campaigns.txt)%100 scripts/slurm-calibrate.sbatch campaigns.txt OUT_DIR
#   sbatch --dependency=afterany:JOBID --wrap "build/simucal summarize --reports_dir OUT_DIR --out OUT_DIR/summary.csv"
#
# Memory: a refit holds its samples, 60 bytes each, plus about 100 MB (a
# 1 kHz run of 8 h: 29 M samples, 1.8 GB); set --mem to fit the longest log.
# Flags after OUT_DIR go to calibrate (e.g. --cache_dir=/scratch/$USER/simucal).
#SBATCH --job-name=simucal-calibrate
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:20:00
#SBATCH --output=simucal-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=1-N $0 CAMPAIGNS_TXT OUT_DIR [CALIBRATE_FLAGS...]" >&2
  exit 2
fi
list="$1"
out="$2"
shift 2
campaign="$(sed -n "${SLURM_ARRAY_TASK_ID}p" "$list")"
if [ -z "$campaign" ]; then
  echo "$list has no line ${SLURM_ARRAY_TASK_ID}" >&2
  exit 2
fi
# Slurm runs a copy of this script from its spool: the simucal folder is the
# submission folder.
root="${SLURM_SUBMIT_DIR:-$(pwd)}"
exec "$root/scripts/batch" --one "$out" "$campaign" "$@"
