#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# Writes ../lab_voronoi.toml, the design of data/lab_voronoi (issue 13): Voronoi columns at the
# lab's geometry (R_i = 23 mm, 2 mm cells, phi_i 0.8) over alpha, inter-particle mu_p and base
# friction mu_w. Two blocks, cheapest and most needed first:
#   A. the lab's own aspect ratio (alpha = 2.17, H_i = 50 mm), a 4 x 3 grid of mu_p x mu_w:
#      what the published piles calibrate against (R_inf at H_i = 50 mm only);
#   B. a maximin Latin hypercube of 16 points in (log alpha, mu_p, mu_w) over alpha 0.3-5,
#      mu_p 0.05-0.8, mu_w 0.05-0.5: the master curve Rr(alpha_eff) and the response surface;
#   C. second seeds at four block-A points (the seed scatter at the calibration's alpha).
# mu_w spans the tilt tests of data/experiments/man_tilt.csv (0.06-0.25) and the paper's 0.4.
# Deterministic: numpy's PCG64 with a fixed seed; run with /usr/bin/python3 (numpy).
import numpy as np

rng = np.random.default_rng(20261221)
# Block A row by row, the tilt tests' middle first (a sweep runs in file order): mu_w 0.15, then
# 0.06 (glass on PMMA or paper), then 0.3.
A = [(2.17, mp, mw, 1) for mw in (0.15, 0.06, 0.3) for mp in (0.1, 0.3, 0.5, 0.8)]
lo = np.array([np.log(0.3), 0.05, 0.05])
hi = np.array([np.log(5.0), 0.8, 0.5])
n, best, best_d = 16, None, -1.0
for _ in range(4000):
    u = np.stack([(rng.permutation(n) + rng.random(n)) / n for _ in range(3)], axis=1)
    d = min(np.linalg.norm(u[i] - u[j]) for i in range(n) for j in range(i + 1, n))
    if d > best_d:
        best, best_d = u, d
x = lo + best * (hi - lo)
B = sorted([(float(np.exp(p[0])), float(p[1]), float(p[2]), 1) for p in x])  # cheap first
C = [(2.17, mp, mw, 2) for (mp, mw) in ((0.1, 0.06), (0.3, 0.15), (0.5, 0.3), (0.8, 0.06))]

head = '''# The lab-scale Voronoi design of issue 13 (data/lab_voronoi; written by
# examples/lab_voronoi/make_design.py, which says why these points): the lab's column geometry
# (R_i = 23 mm, 2 mm Voronoi cells rounded by R_s = 0.1 mm, dense phi_i 0.8, restitution 0.1,
# one species of density 2,550 kg/m^3, between glass 2,500 and sand 2,650) over alpha, mu_p
# (= mu_11) and mu_w: block A at the lab's alpha 2.17 (12), block B a Latin hypercube over
# alpha 0.3-5 (16, cheapest first), block C second seeds at 4 points of A. Long: about an hour
# per alpha-2 column on 2 cores, growing as alpha^2; run in the background and resume:
#   nice -n 19 pilelab sweep examples/lab_voronoi.toml -o lab_voronoi --parallel 1 --threads-per-case 2
[sweep]
name = "lab_voronoi"
output = "lab_voronoi"

[base]
seed = 1

[base.grains]
shape = "voronoi"
diameter_m = 0.002
sphero_radius_over_d = 0.05

[[base.species]]
name = "grain"
number_fraction = 1.0
density_kg_m3 = 2550.0
mu = 0.3
mu_base = 0.4

[base.column]
radius_m = 0.023
aspect_ratio = 2.17
packing = "voronoi"
solid_fraction = 0.8

[base.base]
kind = "flat"

[base.time]
t_end_s = 2.0

[base.output]
observe_interval_s = 0.005
snapshot_interval_s = 0.0
'''
# Cases that blew up at the default step ("grains interpenetrate", exit 3) run at half of it
# squared (dt_multiplicity 8: dt / sqrt 2). mu_p 0.8 on mu_w 0.3 did within 10 ms of the release
# (data/lab_voronoi/README.md); at N = 8 its first 20 ms held (largest overlap 1.75 % of d).
N8 = {(2.17, 0.8, 0.3, 1)}
out = [head]
for block, rows in (("A", A), ("B", B), ("C", C)):
    for (a, mp, mw, seed) in rows:
        extra = '"time.dt_multiplicity" = 8\n' if (a, mp, mw, seed) in N8 else ""
        out.append(f'\n[[case]]   # {block}\nalpha = {a:.4g}\nmu_11 = {mp:.3g}\nmu_w = {mw:.3g}\nseed = {seed}\n{extra}')
open("../lab_voronoi.toml", "w").write("".join(out))
print(f"{len(A)} + {len(B)} + {len(C)} cases; block B min distance {best_d:.3f} (unit cube)")
