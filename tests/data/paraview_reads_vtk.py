# SPDX-License-Identifier: MIT
# pvbatch script (tests/data/CMakeLists.txt): ParaView opens the .pvd of `pilelab export --vtk`
# and reads, at the last time, every cell (face polygon, or triangle of `--rounded`) the last
# .vtu declares, with its cell data (and, given --normals, the point Normals); exits 1 otherwise.
import os
import re
import sys

from paraview.simple import OpenDataFile

path = sys.argv[1]
last = re.findall(r'file="([^"]+)"', open(path).read())[-1]
head = open(os.path.join(os.path.dirname(path), last)).read(400)
cells = int(re.search(r'NumberOfCells="(\d+)"', head).group(1))
r = OpenDataFile(path)
times = list(r.TimestepValues) if r.TimestepValues else []
r.UpdatePipeline(times[-1] if times else 0.0)
info = r.GetDataInformation()
arrays = list(r.CellData.keys())
print("cells", info.GetNumberOfCells(), "points", info.GetNumberOfPoints(), "arrays", arrays,
      "times", len(times), "bounds", info.GetBounds())
ok = cells > 0 and info.GetNumberOfCells() == cells and {"grain", "species", "radius_m"} <= set(arrays)
if "--normals" in sys.argv[2:]:
    print("point arrays", list(r.PointData.keys()))
    ok = ok and "Normals" in r.PointData.keys()
sys.exit(0 if ok else 1)
