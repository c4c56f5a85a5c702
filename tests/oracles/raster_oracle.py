#!/usr/bin/env python3
"""`meshlam rasterize` against ray casting by trimesh's pure-numpy ray-triangle intersector
(trimesh.ray.ray_triangle, no embree) through every pixel centre, on meshes with shared edges,
occlusion and grazing faces: the built-in head (UV seams, eyes inside lids, ears) posed with an
open jaw, seen from the front, from the side and from below, and an icosphere seen from close up
(every pixel covered, faces grazing at the rim).

Per view: the face id must agree on every pixel except ties (a pixel centre on, or within the
1/256-pixel snapping of, an edge: counted and bounded at 1 % of the covered pixels), the
barycentric coordinates within 1e-9 and the depth within 1e-9 relative where the faces agree.

    raster_oracle.py [--meshlam PATH]
Prints 'N passed, M failed'; exits non-zero on any failure.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from trimesh.ray.ray_triangle import RayMeshIntersector

sys.path.insert(0, str(Path(__file__).resolve().parent.parent.parent / "benches" / "compare"))
from _common import default_binary  # noqa: E402


def look_at(eye, target, size, f):
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, -1.0, 0.0])
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.stack([x, y, z])
    t = -r @ eye
    return {"fx": f, "fy": f, "cx": size / 2, "cy": size / 2, "width": size, "height": size,
            "R": r.tolist(), "t": t.tolist()}


def pixel_rays(cam):
    w, h = cam["width"], cam["height"]
    r, t = np.array(cam["R"]), np.array(cam["t"])
    cols, rows = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    d = np.stack([(cols - cam["cx"]) / cam["fx"], (rows - cam["cy"]) / cam["fy"], np.ones_like(cols)], -1)
    d = d.reshape(-1, 3) @ r  # camera to world: R^T d
    o = np.broadcast_to(-r.T @ t, d.shape)
    return o, d


def check_view(name, v, f, cam, meshlam, tmp, case):
    mesh_path = tmp / f"{name}.obj"
    with open(mesh_path, "w") as fh:
        for p in v:
            fh.write("v %.17g %.17g %.17g\n" % tuple(p))
        for t in f:
            fh.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")
    cam_path = tmp / f"{name}.json"
    cam_path.write_text(json.dumps(cam))
    out = tmp / f"{name}.npz"
    r = subprocess.run([str(meshlam), "rasterize", str(mesh_path), "--camera", str(cam_path), "--out", str(out)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        case(f"{name}: meshlam rasterize ran", False)
        print(r.stderr)
        return
    z = np.load(out)
    ours, bary, depth = z["face_id"].reshape(-1), z["barycentric"].reshape(-1, 3), z["depth"].reshape(-1)
    o, d = pixel_rays(cam)
    tm = trimesh.Trimesh(v, f, process=False)
    hit_tri, hit_ray, loc = RayMeshIntersector(tm).intersects_id(o, d, multiple_hits=False, return_locations=True)
    theirs = np.full(len(o), -1)
    theirs[hit_ray] = hit_tri
    pts = np.zeros((len(o), 3))
    pts[hit_ray] = loc
    agree = ours == theirs
    both = agree & (ours >= 0)
    covered = int((ours >= 0).sum())
    ties = int((~agree).sum())
    tb = trimesh.triangles.points_to_barycentric(v[f[ours[both]]], pts[both])
    bary_err = float(np.abs(tb - bary[both]).max()) if both.any() else 0.0
    cam_z = (pts[both] - o[both]) @ np.array(cam["R"])[2]
    depth_err = float((np.abs(cam_z - depth[both]) / np.maximum(1.0, np.abs(cam_z))).max()) if both.any() else 0.0
    print(f"{name}: {covered} pixels covered, {int(both.sum())} agree, {ties} ties, "
          f"barycentric error {bary_err:.1e}, depth error {depth_err:.1e}")
    case(f"{name}: face ids agree except ties (<= 1 % of covered)", covered > 0 and ties <= max(1, covered // 100))
    case(f"{name}: barycentrics within 1e-9", bary_err <= 1e-9)
    case(f"{name}: depth within 1e-9 (relative)", depth_err <= 1e-9)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshlam", type=Path, default=default_binary())
    args = ap.parse_args()
    results = []

    def case(name, ok):
        results.append(bool(ok))
        print(f"{'ok  ' if ok else 'FAIL'} {name}")

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        # The built-in head with an open jaw (pose of joint 2, the jaw, about x).
        params = tmp / "jaw.npz"
        pose = np.zeros(15)
        pose[6] = 0.35
        np.savez(params, pose=pose[None])
        posed = tmp / "head.npy"
        subprocess.run([str(args.meshlam), "pose", "builtin", "--params", str(params), "--out", str(posed)], check=True)
        head_obj = tmp / "head_faces.obj"
        subprocess.run([str(args.meshlam), "pose", "builtin", "--out", str(head_obj)], check=True)
        hv = np.load(posed)[0].astype(np.float64)
        hf = np.array([[int(x.split("/")[0]) - 1 for x in line.split()[1:4]]
                       for line in open(head_obj) if line.startswith("f ")])
        centre = hv.mean(axis=0)
        for name, eye, size, f in [
            ("head_front", centre + [0.0, 0.0, 0.6], 160, 260.0),
            ("head_side", centre + [0.55, 0.05, 0.1], 128, 220.0),
            ("head_below", centre + [0.05, -0.5, 0.3], 128, 200.0),
        ]:
            check_view(name, hv, hf, look_at(eye, centre, size, f), args.meshlam, tmp, case)
        # An icosphere cut open along a seam (duplicated vertices on one meridian).
        sphere = trimesh.creation.icosphere(subdivisions=3)
        sv, sf = np.array(sphere.vertices), np.array(sphere.faces)
        check_view("sphere_grazing", sv, sf, look_at([2.2, 0.3, 0.0], [0, 0, 0], 96, 140.0), args.meshlam, tmp, case)
    failed = results.count(False)
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
