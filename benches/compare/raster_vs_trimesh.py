#!/usr/bin/env python3
"""Times the R and U operators against the independent reference of the raster oracle and
against the memory they write, in the same run.

Inputs: the built-in head at rest (`meshlam pose builtin`, an OBJ with UVs) and, when
FLAME_TEMPLATE_OBJ names it, the FLAME template, each seen from the front by a 512 x 512
pinhole camera framing it.

- Rasterization: `meshlam bench rasterize` (median of N) against trimesh's pure-numpy ray
  caster (trimesh.ray.ray_triangle, no embree) through the 262,144 pixel centres, the first hit
  per ray (median of --reference-repeat runs); ratio trimesh / ours.
- Unwrap: `meshlam bench unwrap --size 1024` (the raster and the texel map of the UV layout
  built once, before), the photo being the flat render of the same view.
- The memory bound: the bytes each operation writes (raster: face id int32, barycentrics 3 x
  float64, depth float64 per pixel; unwrap: the float32 texture of the photo's channels, the
  seen mask and the float32 weight per texel), and numpy's copy of that many bytes (one
  `np.copyto` between two preallocated buffers, median of 20) as the floor on this machine;
  ours / copy is how far from that floor we are.

A slow ratio is reported, never a failure; the exit code is non-zero only on errors.

    benches/compare/raster_vs_trimesh.py [--repeat N] [--reference-repeat M] [--meshlam PATH]
                                         [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from trimesh.ray.ray_triangle import RayMeshIntersector

from _common import default_binary, have_binary, ratio, read_obj, timed

SIZE = 512
ATLAS = 1024


def framing_camera(v):
    """A camera on +z looking at the mesh's centre, the mesh filling ~85 % of the height."""
    lo, hi = v.min(0), v.max(0)
    centre = (lo + hi) / 2
    extent = max(hi[0] - lo[0], hi[1] - lo[1])
    distance = 3.0 * extent
    f = 0.85 * SIZE * (distance - (hi[2] - centre[2])) / extent
    eye = centre + np.array([0.0, 0.0, distance])
    r = np.diag([1.0, -1.0, -1.0])
    t = -r @ eye
    return {"fx": f, "fy": f, "cx": SIZE / 2, "cy": SIZE / 2, "width": SIZE, "height": SIZE,
            "R": r.tolist(), "t": t.tolist()}


def pixel_rays(cam):
    r, t = np.array(cam["R"]), np.array(cam["t"])
    cols, rows = np.meshgrid(np.arange(SIZE) + 0.5, np.arange(SIZE) + 0.5)
    d = np.stack([(cols - cam["cx"]) / cam["fx"], (rows - cam["cy"]) / cam["fy"], np.ones_like(cols)], -1)
    d = d.reshape(-1, 3) @ r
    o = np.broadcast_to(-r.T @ t, d.shape).copy()
    return o, d


def bench(meshlam: Path, args: list[str]) -> dict:
    out = subprocess.run([str(meshlam), "bench", *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def copy_seconds(n_bytes: int) -> float:
    a = np.ones(n_bytes // 8 + 1)
    b = np.empty_like(a)
    return timed(lambda: np.copyto(b, a), 20)["median_seconds"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--reference-repeat", type=int, default=1)
    ap.add_argument("--meshlam", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args()
    meshlam = a.meshlam or default_binary()
    if not have_binary(meshlam, "raster_vs_trimesh"):
        return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        head = tmp / "builtin.obj"
        subprocess.run([str(meshlam), "pose", "builtin", "--out", str(head)], check=True, capture_output=True)
        inputs = [("builtin head", head)]
        flame = os.environ.get("FLAME_TEMPLATE_OBJ")
        if flame and Path(flame).is_file():
            inputs.append(("FLAME template", Path(flame)))
        else:
            print("FLAME template: skipped (set FLAME_TEMPLATE_OBJ to include it)")
        for name, path in inputs:
            v, f = read_obj(path)
            cam = framing_camera(v)
            cam_path = tmp / "cam.json"
            cam_path.write_text(json.dumps(cam))
            ours = bench(meshlam, ["rasterize", str(path), "--camera", str(cam_path), "--repeat", str(a.repeat)])
            mesh = trimesh.Trimesh(v, f, process=False)
            o, d = pixel_rays(cam)
            caster = RayMeshIntersector(mesh)
            ref = timed(lambda: caster.intersects_first(o, d), a.reference_repeat)
            raster_bytes = SIZE * SIZE * (4 + 24 + 8)
            copy = copy_seconds(raster_bytes)
            photo = tmp / "photo.png"
            subprocess.run([str(meshlam), "render", str(path), "--camera", str(cam_path), "--out", str(photo)],
                           check=True, capture_output=True)
            unw = bench(meshlam, ["unwrap", str(path), "--image", str(photo), "--camera", str(cam_path),
                                  "--size", str(ATLAS), "--repeat", str(a.repeat)])
            unwrap_bytes = ATLAS * ATLAS * (4 * 4 + 1 + 4)
            unwrap_copy = copy_seconds(unwrap_bytes)
            row = {
                "input": name, "faces": len(f),
                "rasterize_seconds": ours["median_seconds"], "trimesh_seconds": ref["median_seconds"],
                "trimesh_over_ours": ratio(ref["median_seconds"], ours["median_seconds"]),
                "raster_bytes": raster_bytes, "raster_copy_seconds": copy,
                "rasterize_over_copy": ours["median_seconds"] / copy,
                "unwrap_seconds": unw["median_seconds"], "unwrap_bytes": unwrap_bytes,
                "unwrap_copy_seconds": unwrap_copy, "unwrap_over_copy": unw["median_seconds"] / unwrap_copy,
            }
            rows.append(row)
            print(f"{name} ({len(f)} faces), {SIZE} x {SIZE}:")
            print(f"  rasterize: ours {ours['median_seconds'] * 1e3:.2f} ms, trimesh ray casting "
                  f"{ref['median_seconds'] * 1e3:.0f} ms, ratio {row['trimesh_over_ours']:.0f}x")
            print(f"  rasterize writes {raster_bytes / 2**20:.1f} MiB: a numpy copy of as many bytes takes "
                  f"{copy * 1e3:.2f} ms; ours / copy {row['rasterize_over_copy']:.1f}")
            print(f"  unwrap {ATLAS} x {ATLAS}: ours {unw['median_seconds'] * 1e3:.2f} ms, writes "
                  f"{unwrap_bytes / 2**20:.1f} MiB (copy {unwrap_copy * 1e3:.2f} ms); ours / copy "
                  f"{row['unwrap_over_copy']:.1f}")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
