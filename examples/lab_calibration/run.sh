#!/bin/sh
# The lab calibration (README.md here): glass and sand friction of the paper's Voronoi grains
# from the published piles, the 1:1 mixture predicted.
#   examples/lab_calibration/run.sh          surrogate stage on the shipped design, every plate
#   DEM=1 examples/lab_calibration/run.sh    then the DEM refinement on the assumed plate (P400):
#                                            lab-scale columns, hours on 2 cores (resumes)
# PILELAB names the program (default: the build/ of this checkout); WORK the output folder.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
pilelab=${PILELAB:-$here/../../build/bin/pilelab}
work=${WORK:-work}
cd "$here"
mkdir -p "$work"
fast="--set dem.enabled=false --set prediction.dem=false"
# 1. surrogate only, one fit per plate of the tilt table (milliseconds each)
for plate in P400 P800 PMMA paper80; do
    # shellcheck disable=SC2086
    "$pilelab" calibrate calib.toml --json -o "$work/surrogate_$plate" \
        --set "experiment.base_material=$plate" $fast >"$work/surrogate_$plate.json"
done
/usr/bin/env python3 - "$work" <<'PY'
import json, sys
work = sys.argv[1]
f = lambda x, p=3: "inf" if x is None else f"{x:.{p}f}"
print("plate     mu_glass        mu_sand         mu_w glass / sand  chi2   mixture R_inf (mm)")
for plate in ("P400", "P800", "PMMA", "paper80"):
    j = json.load(open(f"{work}/surrogate_{plate}.json"))
    b, sd, m = j["best"], j["sd"], j["mixtures"][0]
    mm = lambda x: None if x is None else 1000 * x
    print(f"{plate:9s} {f(b['mu_11'])} +- {f(sd['mu_11'])}  {f(b['mu_22'])} +- {f(sd['mu_22'])}"
          f"  {f(b['mu_w_1'])} / {f(b['mu_w_2'])}     {f(j['chi2'], 2)}"
          f"   {f(mm(m['R_inf_predicted_m']), 1)} +- "
          f"{f(None if m['Rr_predicted_sd'] is None else 23 * m['Rr_predicted_sd'], 1)}"
          f" (lab {f(mm(m['R_inf_measured_m']), 1)})")
PY
# 2. the DEM refinement on the assumed plate (calib.toml), if asked for
if [ "${DEM:-0}" = 1 ]; then
    "$pilelab" calibrate calib.toml --json -o "$work/calibration" >"$work/calibration.json"
    sed -n '/"best"/,/"chi2"/p' "$work/calibration.json"
fi
