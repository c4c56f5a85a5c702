#!/usr/bin/env python3
"""The network side of the main job, in a few lines: a network (here, numpy standing in for
PyTorch / JAX) predicts per-vertex offsets for the head template; they are written to an .npy,
`meshlam avatar` turns them into an animatable glTF avatar, and the .glb is read back and
checked.

    python examples/network_side.py [--meshlam PATH] [--out DIR]

Needs numpy only. The binary defaults to $MESHLAM_BIN, else target/release/meshlam (build it
with `cargo build --release -p netbridge --bin meshlam`).
"""

import argparse
import json
import os
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def run(exe, *args):
    r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"meshlam {args[0]} failed: {r.stderr.strip()}")
    return r.stdout


def read_glb(path):
    """The JSON chunk of a .glb, and the length of its binary chunk."""
    data = Path(path).read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and length == len(data), "not a glTF 2.0 binary"
    json_len, json_type = struct.unpack_from("<II", data, 12)
    assert json_type == 0x4E4F534A, "the first chunk is not JSON"
    doc = json.loads(data[20 : 20 + json_len])
    bin_len = struct.unpack_from("<I", data, 20 + json_len)[0]
    return doc, bin_len


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshlam", type=Path, default=Path(os.environ.get("MESHLAM_BIN", REPO / "target" / "release" / "meshlam")))
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    out = a.out or Path(tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)

    # The template the network predicts offsets for (FLAME's keys: v_template, f, region_*).
    run(a.meshlam, "convert-model", "builtin", out / "head.npz")
    head = np.load(out / "head.npz")
    v, scalp = head["v_template"], head["region_scalp"]

    # "Network output": float32 offsets, outward over the scalp and a little noise everywhere
    # (meshlam clips them per part: hair 8 cm, neck 2 cm, face 3 mm, eyes 0).
    rng = np.random.default_rng(0)
    centre = v[scalp].mean(0) - np.array([0.0, 0.05, 0.0])
    d = np.zeros_like(v)
    d[scalp] = 0.04 * (v[scalp] - centre) / np.linalg.norm(v[scalp] - centre, axis=1, keepdims=True)
    d += rng.normal(0.0, 0.0005, d.shape)
    np.save(out / "offsets.npy", d.astype(np.float32))

    # An animation: 2 s at 25 fps, the jaw opening and the head turning.
    frames = 50
    t = np.arange(frames) / 25.0
    pose = np.zeros((frames, 15))
    pose[:, 4] = 0.3 * np.sin(np.pi * t)  # neck yaw
    pose[:, 6] = 0.15 * (1 - np.cos(2 * np.pi * t)) / 2  # jaw
    np.savez(out / "anim.npz", pose=pose, fps=np.array(25.0))

    summary = json.loads(run(a.meshlam, "avatar", "builtin", "--offsets", out / "offsets.npy",
                             "--anim", out / "anim.npz", "--out", out / "avatar.glb", "--json"))
    doc, bin_len = read_glb(out / "avatar.glb")
    prim = doc["meshes"][0]["primitives"][0]
    names = doc["meshes"][0]["extras"]["targetNames"]
    assert len(prim["targets"]) == len(names) == summary["gltf"]["morph_targets"]
    assert len(doc["skins"][0]["joints"]) == 5 and len(doc["animations"]) == 1
    assert doc["accessors"][prim["attributes"]["POSITION"]]["count"] == summary["gltf"]["vertices"]
    steps = summary["iterations"]
    print(f"avatar: {out / 'avatar.glb'} ({summary['file_bytes'] / 1e6:.2f} MB, binary chunk {bin_len} bytes)")
    print(f"  vertices {steps[0]['vertices_in']} -> " + " -> ".join(str(s["vertices_out"]) for s in steps)
          + f", {len(names)} morph targets, {summary['gltf']['frames']} frames, {summary['seconds']['total']:.2f} s")
    print("  clipped per part (iteration 1): " + ", ".join(f"{c['part']} {c['clipped']}" for c in steps[0]["clipped"]))
    print("ok")


if __name__ == "__main__":
    main()
