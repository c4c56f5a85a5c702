//! netbridge::tensor against files numpy, scipy and the safetensors package wrote
//! (tests/oracles/flame_tensor_check.py writes them; `MESHLAM_TENSOR_FIXTURES` points at a fresh
//! set), and files we write for them to read back (into `MESHLAM_TENSOR_OUT` when set, else a
//! temporary folder read back here).

use netbridge::tensor::{
    bf16, f16, read_csr_npz, read_npy, read_npz, read_safetensors, read_tensors, write_csr_npz,
    write_npy, write_npz, write_safetensors, Array, Compression, DType, TensorError, Tensors,
};
use std::borrow::Cow;
use std::path::PathBuf;

fn fixtures() -> PathBuf {
    meshlam_tests::fixture_dir("flame/tensor", "MESHLAM_TENSOR_FIXTURES")
}

/// `np.arange(24).reshape(2, 3, 4) * 0.5 - 3.0`
fn f64_values() -> Vec<f64> {
    (0..24).map(|i| f64::from(i) * 0.5 - 3.0).collect()
}

/// `np.arange(12, dtype=float32).reshape(3, 4) * 0.25`
fn f32_values() -> Vec<f32> {
    (0..12).map(|i| i as f32 * 0.25).collect()
}

/// The 4 x 5 matrix DENSE of the script.
fn dense() -> [[f64; 5]; 4] {
    [
        [0.0, 1.5, 0.0, 0.0, -2.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0, 0.0, 0.0, 4.25, 0.0],
        [0.0, 0.0, 5.0, 0.0, 0.0],
    ]
}

fn sparse_dense() -> netbridge::tensor::sprs::CsMat<f64> {
    let mut tri = netbridge::tensor::sprs::TriMat::new((4, 5));
    for (i, row) in dense().iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            if v != 0.0 {
                tri.add_triplet(i, j, v);
            }
        }
    }
    tri.to_csr()
}

fn to_dense(m: &netbridge::tensor::sprs::CsMat<f64>) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; m.cols()]; m.rows()];
    for (v, (i, j)) in m.iter() {
        out[i][j] += *v;
    }
    out
}

#[test]
fn numpy_npy_files_read_exactly() {
    let d = fixtures();
    let a = read_npy(d.join("f64_c.npy")).unwrap();
    assert_eq!(a.shape(), &[2, 3, 4]);
    assert_eq!(a.to_vec::<f64>().unwrap(), f64_values());

    let b = read_npy(d.join("f32_fortran.npy")).unwrap();
    assert_eq!(b.shape(), &[3, 4]);
    assert_eq!(b.to_vec::<f32>().unwrap(), f32_values());

    let c = read_npy(d.join("i32_big_endian.npy")).unwrap();
    assert_eq!(c.dtype(), DType::I32);
    assert_eq!(c.to_vec::<i32>().unwrap(), vec![-2, -1, 0, 1, 2, 3]);

    let e = read_npy(d.join("f64_big_endian_fortran.npy")).unwrap();
    assert_eq!(e.shape(), &[3, 4]);
    assert_eq!(e.to_vec::<f64>().unwrap(), f64_values()[..12].to_vec());

    let i = read_npy(d.join("i64.npy")).unwrap();
    let want: Vec<i64> = (0..10).map(|k| (k - 5) * 1_000_000_007).collect();
    assert_eq!(i.to_vec::<i64>().unwrap(), want);

    let u = read_npy(d.join("u32.npy")).unwrap();
    assert_eq!(u.to_vec::<u32>().unwrap(), vec![0, 1, u32::MAX]);

    let u8s = read_npy(d.join("u8.npy")).unwrap();
    let want: Vec<u8> = (0..7).map(|k| (k * 40 % 256) as u8).collect();
    assert_eq!(u8s.to_vec::<u8>().unwrap(), want);

    let bo = read_npy(d.join("bool.npy")).unwrap();
    assert_eq!(
        bo.to_vec::<bool>().unwrap(),
        vec![true, false, true, false, true]
    );

    let s = read_npy(d.join("scalar.npy")).unwrap();
    assert_eq!(s.shape(), &[] as &[usize]);
    assert_eq!(s.to_vec::<f64>().unwrap(), vec![2.5]);

    let z = read_npy(d.join("empty.npy")).unwrap();
    assert_eq!(z.shape(), &[0, 3]);
    assert!(z.is_empty());

    let un = read_npy(d.join("unicode.npy")).unwrap();
    assert_eq!(un.dtype(), DType::Unicode(3));
    assert_eq!(un.to_strings().unwrap(), vec!["csr"]);

    for v in ["v2.npy", "v3.npy"] {
        let a = read_npy(d.join(v)).unwrap();
        assert_eq!(a.to_vec::<f64>().unwrap(), f64_values(), "{v}");
    }
}

/// `HALF_VALUES` and `BF16_VALUES` of the script, rounded here by the `half` crate.
const HALF_VALUES: [f64; 5] = [0.1, -2.5, 65504.0, 5.960464477539063e-08, 1.0 / 3.0];
const BF16_VALUES: [f64; 5] = [1.0, -0.1, 2.71, 1e30, -7.346839692639297e-40];

fn metadata() -> Vec<(String, String)> {
    vec![
        ("format".into(), "np".into()),
        ("source".into(), "flame_tensor_check".into()),
    ]
}

/// The entries of the script's `safetensors_entries()`.
fn safetensors_entries() -> Tensors {
    let mut t = Tensors::new("rust.safetensors");
    t.insert("f64", Array::from_vec(&[2, 3, 4], f64_values()).unwrap());
    t.insert("f32", Array::from_vec(&[3, 4], f32_values()).unwrap());
    let h: Vec<f16> = HALF_VALUES.iter().map(|&x| f16::from_f64(x)).collect();
    t.insert("f16", Array::from_vec(&[5], h).unwrap());
    let i: Vec<i64> = (0..10).map(|k| (k - 5) * 1_000_000_007).collect();
    t.insert("i64", Array::from_vec(&[10], i).unwrap());
    t.insert(
        "i32",
        Array::from_vec(&[5], vec![-2i32, -1, 0, 1, 2]).unwrap(),
    );
    let u: Vec<u8> = (0..7).map(|k| (k * 40 % 256) as u8).collect();
    t.insert("u8", Array::from_vec(&[7], u).unwrap());
    let b: Vec<bool> = (0..5).map(|k| k % 2 == 0).collect();
    t.insert("bool", Array::from_vec(&[5], b).unwrap());
    t.insert(
        "empty",
        Array::from_vec(&[0, 3], Vec::<f32>::new()).unwrap(),
    );
    t.insert("scalar", Array::scalar(2.5f64));
    t.metadata_mut().extend(metadata());
    t
}

#[test]
fn half_precision_npy_and_safetensors_files_read_exactly() {
    let d = fixtures();
    let h = read_npy(d.join("f16.npy")).unwrap();
    assert_eq!(h.dtype(), DType::F16);
    assert_eq!(h.shape(), &[1, 5]);
    let want: Vec<f64> = HALF_VALUES
        .iter()
        .map(|&x| f16::from_f64(x).to_f64())
        .collect();
    // numpy's rounding to f16 and the half crate's agree, and widening is exact.
    assert_eq!(h.to_f64_vec().unwrap(), want);
    assert_eq!(h.to_f32_vec().unwrap()[1], -2.5);

    let t = read_safetensors(d.join("numpy.safetensors")).unwrap();
    let want = safetensors_entries();
    assert_eq!(t.len(), want.len());
    for (k, a) in want.iter() {
        assert_eq!(t.require(k).unwrap(), a, "{k}");
    }
    assert_eq!(
        t.metadata().clone().into_iter().collect::<Vec<_>>(),
        metadata()
    );
    // The arrays borrow the file's buffer.
    let f64s = t.require("f64").unwrap();
    assert!(matches!(f64s.as_slice::<f64>().unwrap(), Cow::Borrowed(_)));
    // read_tensors picks the format by extension and a key by name.
    let any = read_tensors(d.join("numpy.safetensors")).unwrap();
    assert_eq!(any.pick(&["f32"]).unwrap().1, want.require("f32").unwrap());

    let b = read_safetensors(d.join("bf16.safetensors")).unwrap();
    let w = b.require("w").unwrap();
    assert_eq!((w.dtype(), w.shape()), (DType::BF16, &[5usize, 1][..]));
    let want: Vec<f64> = BF16_VALUES
        .iter()
        .map(|&x| bf16::from_f64(x).to_f64())
        .collect();
    assert_eq!(w.to_f64_vec().unwrap(), want);
    assert_eq!(
        b.metadata().clone().into_iter().collect::<Vec<_>>(),
        metadata()
    );
}

#[test]
fn numpy_npz_files_read_exactly() {
    for name in ["stored.npz", "deflated.npz"] {
        let z = read_npz(fixtures().join(name)).unwrap();
        assert_eq!(z.keys().collect::<Vec<_>>(), vec!["a", "b", "s"], "{name}");
        assert_eq!(
            z.require("a").unwrap().to_vec::<f64>().unwrap(),
            f64_values()
        );
        assert_eq!(
            z.require("b").unwrap().to_vec::<i32>().unwrap(),
            vec![0, 1, 2, 3, 4]
        );
        assert_eq!(z.require("s").unwrap().to_strings().unwrap(), vec!["hi"]);
        match z.require("missing") {
            Err(TensorError::MissingKey { key, .. }) => assert_eq!(key, "missing"),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn scipy_save_npz_reads_exactly() {
    let m = read_csr_npz(fixtures().join("csr.npz")).unwrap();
    assert!(m.is_csr());
    assert_eq!(to_dense(&m), dense().map(|r| r.to_vec()).to_vec());
    let c = read_csr_npz(fixtures().join("csc.npz")).unwrap();
    assert!(c.is_csc());
    assert_eq!(to_dense(&c), dense().map(|r| r.to_vec()).to_vec());
}

#[test]
fn rust_written_files_round_trip() {
    let (out, keep) = match std::env::var_os("MESHLAM_TENSOR_OUT") {
        Some(d) if !d.is_empty() => (PathBuf::from(d), true),
        _ => (
            std::env::temp_dir().join(format!("meshlam-flame-tensor-{}", std::process::id())),
            false,
        ),
    };
    std::fs::create_dir_all(&out).unwrap();
    let a = Array::from_vec(&[2, 3, 4], f64_values()).unwrap();
    let b = Array::from_vec(&[3, 4], f32_values()).unwrap();
    write_npy(out.join("rust_f64.npy"), &a).unwrap();
    write_npy(out.join("rust_f32.npy"), &b).unwrap();
    write_npy(out.join("rust_scalar.npy"), &Array::scalar(-7i64)).unwrap();
    let mut z = Tensors::new("rust.npz");
    z.insert("a", a.clone());
    z.insert("b", Array::from_vec(&[5], vec![0i32, 1, 2, 3, 4]).unwrap());
    z.insert("s", Array::unicode_scalar("hi"));
    write_npz(out.join("rust_stored.npz"), &z, Compression::Stored).unwrap();
    write_npz(out.join("rust_deflated.npz"), &z, Compression::Deflated).unwrap();
    let m = sparse_dense();
    write_csr_npz(out.join("rust_csr.npz"), &m).unwrap();
    write_csr_npz(out.join("rust_csr_from_csc.npz"), &m.to_other_storage()).unwrap();

    assert_eq!(read_npy(out.join("rust_f64.npy")).unwrap(), a);
    assert_eq!(read_npy(out.join("rust_f32.npy")).unwrap(), b);
    for n in ["rust_stored.npz", "rust_deflated.npz"] {
        let back = read_npz(out.join(n)).unwrap();
        assert_eq!(back.iter().count(), 3);
        for (k, v) in z.iter() {
            assert_eq!(back.require(k).unwrap(), v, "{n}:{k}");
        }
    }
    let back = read_csr_npz(out.join("rust_csr.npz")).unwrap();
    assert_eq!(back, m);
    let back = read_csr_npz(out.join("rust_csr_from_csc.npz")).unwrap();
    assert_eq!(back, m);

    let h: Vec<f16> = HALF_VALUES.iter().map(|&x| f16::from_f64(x)).collect();
    let h = Array::from_vec(&[5], h).unwrap();
    write_npy(out.join("rust_f16.npy"), &h).unwrap();
    assert_eq!(read_npy(out.join("rust_f16.npy")).unwrap(), h);
    let st = safetensors_entries();
    write_safetensors(out.join("rust.safetensors"), &st).unwrap();
    let back = read_safetensors(out.join("rust.safetensors")).unwrap();
    for (k, v) in st.iter() {
        assert_eq!(back.require(k).unwrap(), v, "rust.safetensors:{k}");
    }
    let mut b = Tensors::new("rust_bf16.safetensors");
    let w: Vec<bf16> = BF16_VALUES.iter().map(|&x| bf16::from_f64(x)).collect();
    b.insert("w", Array::from_vec(&[5, 1], w).unwrap());
    b.metadata_mut().extend(metadata());
    write_safetensors(out.join("rust_bf16.safetensors"), &b).unwrap();
    // numpy has no bfloat16: an .npy cannot hold it, and the error says so.
    let e = write_npy(out.join("no.npy"), b.require("w").unwrap()).unwrap_err();
    assert!(e.to_string().contains("bfloat16"), "{e}");
    if !keep {
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[test]
fn corrupted_archives_are_refused_with_the_entry_named() {
    let bytes = std::fs::read(fixtures().join("stored.npz")).unwrap();
    // Every truncation point yields an error, never a panic.
    for cut in (0..bytes.len()).step_by(37) {
        assert!(netbridge::tensor::read_npz_bytes(&bytes[..cut], "cut.npz").is_err());
    }
    // Flip the shape of entry `a` in place: (2, 3, 4) -> (9, 3, 4) declares more bytes than present.
    let pos = bytes
        .windows(9)
        .position(|w| w == b"(2, 3, 4)")
        .expect("shape text in the stored archive");
    let mut bad = bytes.clone();
    bad[pos + 1] = b'9';
    match netbridge::tensor::read_npz_bytes(&bad, "bad.npz") {
        Err(TensorError::SizeMismatch { name, .. }) => assert_eq!(name, "bad.npz:a"),
        // The zip CRC check may fire first, and must also name the entry.
        Err(TensorError::Io { name, .. }) => assert_eq!(name, "bad.npz:a"),
        other => panic!("{other:?}"),
    }
}
