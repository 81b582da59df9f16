#!/usr/bin/env bash
# Side-by-side run of LAMMPS (Debian's lammps, MPI) and pilelab (OpenMP) on the LAMMPS peer's own
# settled alpha = 2 column on a rough base (shared/peers), with the same contact law, parameters
# and time step, on 1 and 2 cores. Prints the physics (R99, R_cluster, H_inf, t_max, t_f) and the
# speed (grain-steps/s, ratio pilelab / LAMMPS). Run on an otherwise idle machine:
#   bash bench/peers/run_comparison.sh            (from the repository root; ~15 min)
#   STEPS=20000 bash bench/peers/run_comparison.sh  (a shorter window: the first 0.16 s)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PEERS=${PEERS:-$ROOT/../shared/peers}
OUT=${OUT:-$ROOT/build/peer_runs}
STEPS=${STEPS:-100000}
PILELAB=${PILELAB:-$ROOT/build/bin/pilelab}
T=$(python3 -c "print($STEPS*8e-6)")
mkdir -p "$OUT" && cd "$OUT"
command -v lmp >/dev/null || { echo "LAMMPS is not installed: apt-get install lammps"; exit 2; }
zcat "$PEERS/packings/column_a2r_settled.dump.gz" > column_a2r_settled.dump
/usr/bin/python3 "$ROOT/bench/peers/dump2data.py" column_a2r_settled.dump 12 6.7 column_a2r.data
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
uptime
for np in 1 2; do
  rm -f snap_a2r_np$np.*.dump
  t0=$(date +%s.%N)
  if [ $np = 1 ]; then
    lmp -nocite -var tag a2r -var data column_a2r.data -var T "$T" -var out np1 \
        -log log.collapse_a2r_np1 -screen none -in "$ROOT/bench/peers/in.collapse_from_data.lmp"
  else
    mpirun -np 2 lmp -nocite -var px 2 -var tag a2r -var data column_a2r.data -var T "$T" \
        -var out np2 -log log.collapse_a2r_np2 -screen none \
        -in "$ROOT/bench/peers/in.collapse_from_data.lmp"
  fi
  echo "LAMMPS np=$np: $(python3 -c "import time;print(round(time.time()-$t0,1))") s wall"; uptime
  /usr/bin/python3 "$PEERS/analyse_collapse.py" . a2r np$np 0.2 > lammps_np$np.json
done
for t in 1 2; do
  "$PILELAB" simulate "$ROOT/examples/peer_lammps_a2r.toml" -o pilelab_t$t.h5 --quiet --threads $t \
      --set column.file="$PEERS/packings/column_a2r_settled.dump.gz" --set time.t_end_s="$T"
  uptime
  "$PILELAB" info pilelab_t$t.h5 --json > pilelab_t$t.json
done
/usr/bin/python3 - "$STEPS" <<'PY'
import json, sys
steps = int(sys.argv[1])
L = {n: json.load(open(f"lammps_np{n}.json")) for n in (1, 2)}
P = {t: json.load(open(f"pilelab_t{t}.json")) for t in (1, 2)}
print("\n%-22s %10s %10s %10s %10s" % ("", "LAMMPS 1", "LAMMPS 2", "pilelab 1", "pilelab 2"))
row = lambda name, l, p, f: print("%-22s %10s %10s %10s %10s" % (name, f(l(L[1])), f(l(L[2])), f(p(P[1])), f(p(P[2]))))
cm = lambda v: "%.3f" % v
row("R99 [cm]", lambda r: r["final_R99"], lambda r: 100 * r["R99"], cm)
row("R_cluster [cm]", lambda r: r["final_Rpile"], lambda r: 100 * r["R_cluster"], cm)
row("H_inf [cm]", lambda r: r["final_H_axis"], lambda r: 100 * r["H_inf"], cm)
row("t_max [s]", lambda r: r["t_max"], lambda r: r["t_max"], cm)
row("t_f (KE) [s]", lambda r: r["t_f_KE"] or float("nan"), lambda r: r["t_f"] if r["t_f"] is not None else float("nan"), cm)
row("loop wall [s]", lambda r: r["loop_s"], lambda r: r["wall_s"], lambda v: "%.1f" % v)
gs = lambda r: r["N_grains"] * r["steps"] / r["loop_s"]
gp = lambda r: r["n_grains"] * r["steps"] / r["wall_s"]
row("grain-steps/s", gs, gp, lambda v: "%.3g" % v)
print("\nratio pilelab / LAMMPS: 1 core %.2f, 2 cores %.2f" % (gp(P[1]) / gs(L[1]), gp(P[2]) / gs(L[2])))
PY
