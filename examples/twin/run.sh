#!/bin/sh
# The twin experiment (README.md here): DEM-made lab data at known friction, calibrated back.
#   examples/twin/run.sh                                     (after: cmake --build build -j2)
#   TRUTH=mu_11=0.1,mu_22=0.3 WORK=work_low examples/twin/run.sh
# TRUTH: the true friction (default mu_11=0.2,mu_22=0.6); WORK: the output folder (default
# work); CACHE: the column cache (default work/cache, shared by all truths: every column is
# keyed by its settings); PILELAB: the program. Rerunning resumes from the cache.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
pilelab=${PILELAB:-$here/../../build/bin/pilelab}
truth=${TRUTH:-mu_11=0.2,mu_22=0.6}
work=${WORK:-work}
cache=${CACHE:-work/cache}
cd "$here"
mkdir -p "$work"
t0=$(date +%s)
# 1. the lab: the model at the truth on points.csv (seeds 101, 102)
"$pilelab" calibrate twin.toml --twin "$truth" -o "$work/lab" --set "model.cache_dir=$cache"
t1=$(date +%s)
# 2. calibrate back from the other corner (seeds 1, 2)
"$pilelab" calibrate calib.toml --json -o "$work/calibration" \
    --set "experiment.runout=$work/lab/twin_runout.csv" --set "model.cache_dir=$cache" \
    >"$work/calibration.json"
t2=$(date +%s)
echo "run.sh: twin $((t1 - t0)) s, calibration $((t2 - t1)) s (truth $truth)" |
    tee "$work/timings.txt"
sed -n '/"best"/,/"chi2"/p' "$work/calibration.json"
