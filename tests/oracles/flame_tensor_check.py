#!/usr/bin/env python3
"""numpy / scipy / safetensors parity for netbridge::tensor (.npy, .npz, scipy save_npz CSR,
.safetensors; f16 and bf16 included).

    flame_tensor_check.py --out DIR     write the numpy-made fixtures into DIR (the committed set:
                                        --out tests/fixtures/flame/tensor); tests/tests/
                                        flame_tensor.rs reads them (MESHLAM_TENSOR_FIXTURES=DIR)
    flame_tensor_check.py --check DIR   regenerate into a temporary folder and compare with DIR
                                        (drift check), then run the Rust test that writes files
                                        of its own (MESHLAM_TENSOR_OUT) and read those with numpy
                                        and scipy (scipy.sparse.load_npz for the CSR archives).

Every expected value is a closed formula that the Rust test computes the same way; half-precision
values are rounded by numpy (f16) and ml_dtypes (bf16) here and by the `half` crate there. The
safetensors files are written by the safetensors package (numpy API); it has no bfloat16, so the
bf16 file is assembled here from the format's definition (8-byte header length, JSON header,
little-endian data) with ml_dtypes values.
Prints 'N passed, M failed'; exits non-zero on any failure.
"""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import json
import struct

import ml_dtypes
import numpy as np
import scipy.sparse as sp
from safetensors.numpy import load_file, save_file

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
from _fixtures import cargo_test  # noqa: E402

# The sparse test matrix (4 x 5), written by both sides.
DENSE = np.array(
    [
        [0.0, 1.5, 0.0, 0.0, -2.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0, 0.0, 0.0, 4.25, 0.0],
        [0.0, 0.0, 5.0, 0.0, 0.0],
    ]
)


def f64_values():
    return np.arange(24, dtype=np.float64).reshape(2, 3, 4) * 0.5 - 3.0


def f32_values():
    return np.arange(12, dtype=np.float32).reshape(3, 4) * np.float32(0.25)


# Values rounded to half precision on both sides (numpy / ml_dtypes here, `half` in Rust).
HALF_VALUES = [0.1, -2.5, 65504.0, 5.960464477539063e-08, 1.0 / 3.0]
BF16_VALUES = [1.0, -0.1, 2.71, 1e30, -2.0**-130]
METADATA = {"format": "np", "source": "flame_tensor_check"}


def safetensors_entries():
    return {
        "f64": f64_values(),
        "f32": f32_values(),
        "f16": np.array(HALF_VALUES, dtype=np.float16),
        "i64": (np.arange(10, dtype=np.int64) - 5) * 1000000007,
        "i32": np.arange(5, dtype=np.int32) - 2,
        "u8": (np.arange(7) * 40 % 256).astype(np.uint8),
        "bool": np.arange(5) % 2 == 0,
        "empty": np.zeros((0, 3), dtype=np.float32),
        "scalar": np.array(2.5),
    }


def write_bf16_safetensors(path: Path, arrays: dict):
    """A safetensors file by the format's definition, for dtypes the package's numpy API lacks."""
    header, blobs, offset = {"__metadata__": METADATA}, [], 0
    for name in sorted(arrays):
        raw = np.ascontiguousarray(arrays[name]).tobytes()
        header[name] = {"dtype": "BF16", "shape": list(arrays[name].shape), "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 8)
    path.write_bytes(struct.pack("<Q", len(text)) + text + b"".join(blobs))


def read_bf16_safetensors(path: Path):
    raw = path.read_bytes()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + n])
    meta = header.pop("__metadata__", {})
    out = {}
    for name, info in header.items():
        a, b = info["data_offsets"]
        assert info["dtype"] == "BF16", info
        out[name] = np.frombuffer(raw[8 + n + a : 8 + n + b], dtype=ml_dtypes.bfloat16).reshape(info["shape"])
    return out, meta


def write_fixtures(d: Path):
    d.mkdir(parents=True, exist_ok=True)
    np.save(d / "f64_c.npy", f64_values())
    np.save(d / "f32_fortran.npy", np.asfortranarray(f32_values()))
    np.save(d / "i32_big_endian.npy", (np.arange(6) - 2).astype(">i4"))
    np.save(d / "f64_big_endian_fortran.npy", np.asfortranarray(f64_values()[0]).astype(">f8"))
    np.save(d / "i64.npy", (np.arange(10, dtype=np.int64) - 5) * 1000000007)
    np.save(d / "u32.npy", np.array([0, 1, 4294967295], dtype=np.uint32))
    np.save(d / "u8.npy", (np.arange(7) * 40 % 256).astype(np.uint8))
    np.save(d / "bool.npy", np.arange(5) % 2 == 0)
    np.save(d / "scalar.npy", np.float64(2.5))
    np.save(d / "empty.npy", np.zeros((0, 3)))
    np.save(d / "unicode.npy", np.array("csr"))
    for version in [(2, 0), (3, 0)]:
        with open(d / f"v{version[0]}.npy", "wb") as fh:
            np.lib.format.write_array(fh, f64_values(), version=version)
    np.savez(d / "stored.npz", a=f64_values(), b=np.arange(5, dtype=np.int32), s=np.array("hi"))
    np.savez_compressed(
        d / "deflated.npz", a=f64_values(), b=np.arange(5, dtype=np.int32), s=np.array("hi")
    )
    sp.save_npz(d / "csr.npz", sp.csr_matrix(DENSE))
    sp.save_npz(d / "csc.npz", sp.csc_matrix(DENSE), compressed=False)
    np.save(d / "f16.npy", np.array(HALF_VALUES, dtype=np.float16).reshape(1, 5))
    save_file(safetensors_entries(), str(d / "numpy.safetensors"), metadata=METADATA)
    write_bf16_safetensors(d / "bf16.safetensors", {"w": np.array(BF16_VALUES, dtype=ml_dtypes.bfloat16).reshape(5, 1)})


def check_rust_output(out: Path):
    """Reads what tests/tests/flame_tensor.rs wrote and compares it with the formulas."""
    results = []

    def case(name, ok):
        results.append((name, bool(ok)))
        print(f"{'ok  ' if ok else 'FAIL'} {name}")

    a = np.load(out / "rust_f64.npy")
    case("rust_f64.npy", a.dtype == np.float64 and a.shape == (2, 3, 4) and np.array_equal(a, f64_values()))
    b = np.load(out / "rust_f32.npy")
    case("rust_f32.npy", b.dtype == np.float32 and np.array_equal(b, f32_values()))
    c = np.load(out / "rust_scalar.npy")
    case("rust_scalar.npy", c.shape == () and c.dtype == np.int64 and int(c) == -7)
    for name in ["rust_stored.npz", "rust_deflated.npz"]:
        z = np.load(out / name)
        ok = (
            sorted(z.files) == ["a", "b", "s"]
            and np.array_equal(z["a"], f64_values())
            and z["b"].dtype == np.int32
            and np.array_equal(z["b"], np.arange(5))
            and str(z["s"]) == "hi"
        )
        case(name, ok)
    m = sp.load_npz(out / "rust_csr.npz")
    case("rust_csr.npz (scipy.sparse.load_npz)", m.format == "csr" and np.array_equal(m.toarray(), DENSE))
    m2 = sp.load_npz(out / "rust_csr_from_csc.npz")
    case("rust_csr_from_csc.npz", m2.format == "csr" and np.array_equal(m2.toarray(), DENSE))
    h = np.load(out / "rust_f16.npy")
    case("rust_f16.npy", h.dtype == np.float16 and np.array_equal(h, np.array(HALF_VALUES, dtype=np.float16)))
    st = load_file(str(out / "rust.safetensors"))
    want = safetensors_entries()
    same = sorted(st) == sorted(want) and all(
        st[k].dtype == want[k].dtype and st[k].shape == want[k].shape and np.array_equal(st[k], want[k]) for k in want
    )
    case("rust.safetensors (safetensors.numpy.load_file)", same)
    from safetensors import safe_open

    with safe_open(str(out / "rust.safetensors"), framework="np") as f:
        case("rust.safetensors metadata", f.metadata() == METADATA)
    bf, meta = read_bf16_safetensors(out / "rust_bf16.safetensors")
    expect = np.array(BF16_VALUES, dtype=ml_dtypes.bfloat16).reshape(5, 1)
    case("rust_bf16.safetensors", list(bf) == ["w"] and bf["w"].shape == (5, 1) and np.array_equal(bf["w"].view(np.uint16), expect.view(np.uint16)) and meta == METADATA)
    return results


def compare_dirs(fresh: Path, committed: Path, case):
    for f in sorted(fresh.iterdir()):
        c = committed / f.name
        if not c.is_file():
            case(f"{f.name} present in {committed}", False)
            continue
        if f.suffix == ".safetensors":
            # Compared by content: the writer orders the metadata map arbitrarily.
            if f.name.startswith("bf16"):
                (ta, ma), (tb, mb) = read_bf16_safetensors(f), read_bf16_safetensors(c)
                same = ma == mb and sorted(ta) == sorted(tb) and all(
                    np.array_equal(ta[k].view(np.uint16), tb[k].view(np.uint16)) for k in ta
                )
            else:
                from safetensors import safe_open

                ta, tb = load_file(str(f)), load_file(str(c))
                with safe_open(str(f), framework="np") as fa, safe_open(str(c), framework="np") as fb:
                    meta_same = fa.metadata() == fb.metadata()
                same = meta_same and sorted(ta) == sorted(tb) and all(
                    ta[k].dtype == tb[k].dtype and ta[k].shape == tb[k].shape and np.array_equal(ta[k], tb[k])
                    for k in ta
                )
            case(f"{f.name} unchanged", same)
        elif f.suffix == ".npy":
            a, b = np.load(f), np.load(c)
            case(f"{f.name} unchanged", a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b))
        else:
            za, zb = np.load(f), np.load(c)
            same = sorted(za.files) == sorted(zb.files) and all(
                za[k].dtype == zb[k].dtype and np.array_equal(za[k], zb[k]) for k in za.files
            )
            case(f"{f.name} unchanged", same)


def main():
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", type=Path)
    g.add_argument("--check", type=Path)
    args = ap.parse_args()
    if args.out is not None:
        write_fixtures(args.out)
        print(f"wrote fixtures to {args.out}")
        return 0
    results = []

    def case(name, ok):
        results.append((name, bool(ok)))
        print(f"{'ok  ' if ok else 'FAIL'} {name}")

    with tempfile.TemporaryDirectory() as tmp:
        fix = Path(tmp) / "fixtures"
        out = Path(tmp) / "rust_out"
        out.mkdir()
        write_fixtures(fix)
        compare_dirs(fix, args.check, case)
        env = dict(os.environ, MESHLAM_TENSOR_FIXTURES=str(args.check.resolve()), MESHLAM_TENSOR_OUT=str(out))
        cmd = cargo_test("flame_tensor")
        r = subprocess.run(cmd, cwd=ROOT, env=env)
        case("cargo test --test flame_tensor (writes the Rust files)", r.returncode == 0)
        if r.returncode == 0:
            for name, ok in check_rust_output(out):
                results.append((name, ok))
    failed = sum(1 for _, ok in results if not ok)
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
