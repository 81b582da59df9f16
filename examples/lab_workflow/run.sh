#!/bin/sh
# The tour of pilelab (README.md here): photos -> measure-pile -> experiment table ->
# calibrate -> predicted mixture -> simulate -> render. Everything goes to work/.
#   examples/lab_workflow/run.sh            (after building: cmake --build build -j2)
# PILELAB and LAB_PHOTOS name the programs (default: the build/ of this checkout).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
bin=${BIN:-$here/../../build/bin}
pilelab=${PILELAB:-$bin/pilelab}
lab_photos=${LAB_PHOTOS:-$bin/lab_photos}
cd "$here"
mkdir -p work
t_all=$(date +%s.%N)
step() { # step NAME COMMAND...: runs it and prints its wall time
    name=$1
    shift
    t0=$(date +%s.%N)
    "$@"
    t1=$(date +%s.%N)
    awk -v n="$name" -v a="$t0" -v b="$t1" 'BEGIN { printf "run.sh: %-36s %7.1f s\n", n, b - a }' |
        tee -a work/timings.txt
}
: >work/timings.txt

# 1. the lab: photos of three piles (glass, sand, 1:1) drawn at the published radii
step "1 photos (lab_photos)" "$lab_photos" piles.csv work/photos
# 2. measure them: marker scale, axis from the before photo, eight radii -> experiment table
step "2 pilelab measure-pile" "$pilelab" measure-pile --manifest work/photos/manifest.csv \
    --annotate work/annotated -o work/experiments.csv --json >work/measure.json
# 3. calibrate glass-glass and sand-sand friction on the pure piles; predict the mixture
step "3 pilelab calibrate" "$pilelab" calibrate calib.toml --json >work/calibration.json
# 3b. the same piles against the master curve of the shipped reduced study (surrogate only)
step "3b pilelab calibrate (master curve)" "$pilelab" calibrate calib_master_curve.toml --json \
    >work/calibration_master_curve.json
# 4. run the calibrated model of the mixture with snapshots, and draw the pile as in the lab
step "4 pilelab simulate (prediction)" "$pilelab" simulate work/calibration/calibrated.toml \
    -o work/prediction.h5
step "5 pilelab render" "$pilelab" render work/prediction.h5 --view lab -o work/prediction.png
t_end=$(date +%s.%N)
awk -v a="$t_all" -v b="$t_end" 'BEGIN { printf "run.sh: %-36s %7.1f s\n", "total", b - a }' |
    tee -a work/timings.txt

echo
echo "measured (work/experiments.csv):"
grep -v '^#' work/experiments.csv | cut -d, -f1-7
echo
echo "calibrated (work/calibration.json):"
cat work/calibration.json
echo
echo "surrogate only, master curve of data/reduced_study (work/calibration_master_curve.json):"
cat work/calibration_master_curve.json
echo
echo "report: work/calibration/report.md, plot: work/calibration/calibration.png,"
echo "predicted pile: work/prediction.png (run file work/prediction.h5)"
