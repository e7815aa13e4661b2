#!/usr/bin/env python3
"""Benchmark of tools/usd2reyes.py: converts a generated 250,000-face mesh and prints the time.

    .venv-usd/bin/python tools/bench_usd.py [--faces-per-side 500] [--runs 3]

The mesh is a 500 × 500 quad grid (a Catmull-Clark surface, USD's default) with a face-varying
`st` primvar and a crease along one edge, written as .usdc. Reported: the stage opening and the
conversion (JSON and buffer written) separately, best of the runs, and the whole command as
`reyes` runs it (a new Python process, importing pxr).
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from pxr import Usd, UsdGeom, Sdf, Vt

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import usd2reyes  # noqa: E402


def make_grid(path, n):
    stage = Usd.Stage.CreateNew(path)
    mesh = UsdGeom.Mesh.Define(stage, "/Grid")
    ys, xs = np.mgrid[0 : n + 1, 0 : n + 1]
    points = np.stack([xs.ravel(), np.zeros(xs.size), ys.ravel()], axis=1).astype(np.float32)
    i = (ys[:-1, :-1] * (n + 1) + xs[:-1, :-1]).ravel()
    quads = np.stack([i, i + n + 1, i + n + 2, i + 1], axis=1).astype(np.int32)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(n * n, 4, np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(quads.ravel()))
    mesh.CreateCreaseIndicesAttr(Vt.IntArray.FromNumpy(np.arange(n + 1, dtype=np.int32)))
    mesh.CreateCreaseLengthsAttr(Vt.IntArray([n + 1]))
    mesh.CreateCreaseSharpnessesAttr(Vt.FloatArray([3.0]))
    st = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
        "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying
    )
    st.Set(Vt.Vec2fArray.FromNumpy((points[quads.ravel()][:, [0, 2]] / n).astype(np.float32)))
    stage.GetRootLayer().Save()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--faces-per-side", type=int, default=500)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    n = args.faces_per_side
    with tempfile.TemporaryDirectory() as tmp:
        usd = os.path.join(tmp, "grid.usdc")
        make_grid(usd, n)
        out = os.path.join(tmp, "out", "grid.json")
        os.makedirs(os.path.dirname(out))
        opens, converts, commands = [], [], []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            stage = Usd.Stage.Open(usd)
            t1 = time.perf_counter()
            converter = usd2reyes.Converter(stage, out)
            scene = converter.convert()
            converter.buffer.write(os.path.dirname(out))
            with open(out, "w") as f:
                import json

                json.dump(scene, f)
            t2 = time.perf_counter()
            opens.append(t1 - t0)
            converts.append(t2 - t1)
            del stage
            t3 = time.perf_counter()
            subprocess.run(
                [sys.executable, usd2reyes.__file__, usd, "-o", out, "--report", out + ".report"],
                check=True,
            )
            commands.append(time.perf_counter() - t3)
        size = os.path.getsize(os.path.join(os.path.dirname(out), "grid.bin"))
        print(f"mesh: {n * n:,} faces, {(n + 1) ** 2:,} points, face-varying st, one crease")
        print(f"open stage (best of {args.runs}):   {min(opens) * 1000:8.1f} ms")
        print(f"convert + write (best):      {min(converts) * 1000:8.1f} ms  ({size / 2**20:.1f} MiB buffer)")
        print(f"whole command (best):        {min(commands) * 1000:8.1f} ms  (new Python, pxr import)")


if __name__ == "__main__":
    main()
