# SPDX-License-Identifier: MIT
# pvbatch script (tests/data/CMakeLists.txt): ParaView's three readers of .xdmf files, the XDMF
# reader and the Xdmf3 readers (structured, temporal), load every grain of a run's XDMF with
# its arrays at its last time; exits 1 otherwise.
import sys

from paraview.simple import XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT

path, grains = sys.argv[1], int(sys.argv[2])
ok = True
for name, make in (("XDMFReader", lambda: XDMFReader(FileNames=[path])),
                   ("Xdmf3ReaderS", lambda: Xdmf3ReaderS(FileName=[path])),
                   ("Xdmf3ReaderT", lambda: Xdmf3ReaderT(FileName=[path]))):
    r = make()
    times = list(r.TimestepValues) if r.TimestepValues else []
    r.UpdatePipeline(times[-1] if times else 0.0)
    points = r.GetDataInformation().GetNumberOfPoints()
    arrays = list(r.PointData.keys())
    print(name, "points", points, "arrays", arrays, "times", len(times))
    good = points >= grains and "velocity" in arrays and "radius" in arrays and len(times) > 1
    good = good and any(a.startswith("species (0 = ") for a in arrays)
    ok = ok and good
sys.exit(0 if ok else 1)
