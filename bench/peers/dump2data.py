#!/usr/bin/python3
"""Turn a settled-column LAMMPS dump (id type radius x y z, CGS) into a LAMMPS data file
(atom_style sphere: id type diameter density x y z) so LAMMPS can run the collapse from the very
packing pilelab imports. Written for pilelab's peer comparison (bench/peers/README.md).
usage: dump2data.py settled.dump[.gz] half_width_cm z_top_cm out.data"""
import gzip, sys
fn, L, Ztop, out = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
op = gzip.open if fn.endswith('.gz') else open
lines = op(fn, 'rt').read().splitlines()
n = int(lines[3]); hdr = lines[8].split()[2:]
ix = {k: i for i, k in enumerate(hdr)}
with open(out, 'w') as f:
    f.write('settled column from %s\n\n%d atoms\n2 atom types\n\n' % (fn, n))
    f.write('%g %g xlo xhi\n%g %g ylo yhi\n0 %g zlo zhi\n\nAtoms # sphere\n\n' % (-L, L, -L, L, Ztop))
    for ln in lines[9:9 + n]:
        s = ln.split()
        f.write('%s %s %.7g 2.65 %s %s %s\n' % (s[ix['id']], s[ix['type']], 2 * float(s[ix['radius']]),
                                              s[ix['x']], s[ix['y']], s[ix['z']]))
print('wrote', out, n)
