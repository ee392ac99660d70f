#!/usr/bin/env python3
"""Checks that meshio (and pyvista, VTK's own reader, where installed) read every field of
`sph run --format vtu` (issue 16).

Runs a short CPU dam break twice, as VTU and as PLY (the CPU reference is deterministic, so
the two hold the same particles), then reads every VTU frame with meshio and compares each
field with the PLY frame, bit for bit: the points, velocity, density, pressure and id, one
vertex cell per particle, and the field `spacing`; and the times of particles.pvd with the
frame log of summary.json. With pyvista installed, VTK's XML reader (ParaView's) reads the
same values and its PVD reader the same times. Needs `pip install meshio numpy` (and
optionally `pyvista`); not part of CI.

    cargo build --release -p sph-cli
    python3 benches/vtu_meshio.py [path/to/sph]     # default: target/release/sph
"""

import json
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np

try:
    import pyvista
except ImportError:
    pyvista = None

PLY = np.dtype(
    [(n, "<f4") for n in ("x", "y", "z", "vx", "vy", "vz", "density", "pressure")]
    + [("id", "<u4")]
)


def read_ply(path):
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode()
    n = int(next(l for l in header.splitlines() if l.startswith("element vertex")).split()[2])
    return np.frombuffer(data[end : end + n * PLY.itemsize], dtype=PLY)


def main():
    sph = sys.argv[1] if len(sys.argv) > 1 else "target/release/sph"
    short = ["--backend", "cpu", "--particles", "1500", "--frames", "3", "--fps", "200"]
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        vtu, ply = Path(tmp, "vtu"), Path(tmp, "ply")
        for out, fmt in ((vtu, "vtu"), (ply, "ply")):
            subprocess.run([sph, "run", "--out", str(out), "--format", fmt, *short],
                           check=True, capture_output=True)
        summary = json.loads((vtu / "summary.json").read_text())
        for k in range(summary["particle_files"]):
            m = meshio.read(vtu / f"particles_{k:04}.vtu")
            p = read_ply(ply / f"particles_{k:04}.ply")
            n = len(p)
            checks = {
                "points": np.array_equal(m.points, np.stack([p["x"], p["y"], p["z"]], 1)),
                "velocity": np.array_equal(m.point_data["velocity"],
                                           np.stack([p["vx"], p["vy"], p["vz"]], 1)),
                "density": np.array_equal(m.point_data["density"], p["density"]),
                "pressure": np.array_equal(m.point_data["pressure"], p["pressure"]),
                "id": np.array_equal(m.point_data["id"], p["id"]),
                "vertex cells": len(m.cells) == 1 and m.cells[0].type == "vertex"
                and np.array_equal(m.cells[0].data.ravel(), np.arange(n)),
                "spacing": np.isclose(m.field_data["spacing"][0], summary["spacing"]),
            }
            if pyvista is not None:
                v = pyvista.read(vtu / f"particles_{k:04}.vtu")
                checks["pyvista: every field"] = all(
                    np.array_equal(np.asarray(v.point_data[f]), m.point_data[f])
                    for f in ("velocity", "density", "pressure", "id")
                ) and np.array_equal(np.asarray(v.points), m.points)
                checks["pyvista: vertex cells"] = set(v.celltypes.tolist()) == {1}
            for what, good in checks.items():
                failed += not good
                print(f"frame {k}: {what}: {'ok' if good else 'DIFFERS'}")
        sets = ET.parse(vtu / "particles.pvd").getroot().iter("DataSet")
        times = [float(s.get("timestep")) for s in sets]
        logged = [r["time_s"] for r in summary["frame_log"]]
        good = times == logged
        failed += not good
        print(f"particles.pvd: times {'equal' if good else 'DIFFER from'} the frame log's")
        if pyvista is not None:
            pv_times = list(pyvista.PVDReader(str(vtu / "particles.pvd")).time_values)
            good = pv_times == logged
            failed += not good
            print(f"pyvista PVDReader: times {'equal' if good else 'DIFFER from'} the frame log's")
        per_frame = 7 if pyvista is None else 9
        total = per_frame * summary["particle_files"] + 1 + (pyvista is not None)
    print(f"{total - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
