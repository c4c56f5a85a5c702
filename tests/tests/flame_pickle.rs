//! The restricted unpickler on the synthetic FLAME pickles of tests/oracles/flame_synthetic.py:
//! every array equals what numpy loaded (the script's `model_expected.npz`), and every hostile
//! pickle is refused with the error `hostile/expected.json` names. `MESHLAM_FLAME_SYNTH` points
//! the same tests at a freshly generated (e.g. FLAME-size) set.

use netbridge::tensor::read_npz;
use rig::pickle::{load_pickle, NdArray, Value};
use std::path::PathBuf;

fn dir() -> PathBuf {
    meshlam_tests::fixture_dir("flame/synthetic", "MESHLAM_FLAME_SYNTH")
}

const VARIANTS: [&str; 4] = ["py2_p2.pkl", "py3_p2.pkl", "py3_p4.pkl", "py3_p5.pkl"];

/// The ndarray under `key`, looking through a chumpy `Ch`'s `x`.
fn array<'a>(v: &'a Value, key: &str) -> &'a NdArray {
    match v.get(key) {
        Some(Value::Array(a)) => a,
        Some(Value::Object { class, state }) => {
            assert_eq!(class, "chumpy.ch.Ch");
            match state.get("x") {
                Some(Value::Array(a)) => a,
                other => panic!("{key}: Ch state x is {other:?}"),
            }
        }
        other => panic!("{key}: {:?}", other.map(Value::kind)),
    }
}

#[test]
fn synthetic_flame_pickles_read_exactly() {
    let expected = read_npz(dir().join("model_expected.npz")).unwrap();
    for name in VARIANTS {
        let v = load_pickle(dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        for key in [
            "v_template",
            "f",
            "shapedirs",
            "posedirs",
            "weights",
            "kintree_table",
            "J",
        ] {
            let a = array(&v, key);
            let e = expected.require(key).unwrap();
            assert_eq!(a.shape, e.shape(), "{name}:{key} shape");
            if a.dtype.is_integer() {
                assert_eq!(
                    a.to_i64_vec().unwrap(),
                    e.to_i64_vec().unwrap(),
                    "{name}:{key}"
                );
            } else {
                assert_eq!(a.to_f64_vec(), e.to_f64_vec().unwrap(), "{name}:{key}");
            }
        }
        // The kintree root is uint32 -1 as FLAME stores it.
        assert_eq!(
            array(&v, "kintree_table").to_i64_vec().unwrap()[0],
            4_294_967_295
        );
        let reg = match v.get("J_regressor") {
            Some(Value::Sparse(m)) => m.to_sprs(),
            other => panic!("{name}: J_regressor is {:?}", other.map(Value::kind)),
        };
        let dense = expected.require("J_regressor").unwrap();
        let shape = dense.shape().to_vec();
        assert_eq!((reg.rows(), reg.cols()), (shape[0], shape[1]));
        let d = dense.to_f64_vec().unwrap();
        for r in 0..shape[0] {
            for c in 0..shape[1] {
                let got = reg.get(r, c).copied().unwrap_or(0.0);
                assert_eq!(got, d[r * shape[1] + c], "{name}: J_regressor[{r}, {c}]");
            }
        }
        assert_eq!(v.get("bs_style").and_then(Value::as_str), Some("lbs"));
        assert_eq!(v.get("bs_type").and_then(Value::as_str), Some("lrotmin"));
    }
}

#[test]
fn masks_pickle_reads_exactly() {
    let v = load_pickle(dir().join("masks.pkl")).unwrap();
    let expected = read_npz(dir().join("masks_expected.npz")).unwrap();
    for (key, e) in expected.iter() {
        match v.get(key) {
            Some(Value::Array(a)) => {
                assert_eq!(a.to_i64_vec().unwrap(), e.to_i64_vec().unwrap(), "{key}")
            }
            other => panic!("{key}: {other:?}"),
        }
    }
}

#[derive(serde::Deserialize)]
struct Hostile {
    file: String,
    error: String,
    contains: String,
}

#[test]
fn hostile_pickles_are_refused_with_the_right_error() {
    let list: Vec<Hostile> = serde_json::from_str(
        &std::fs::read_to_string(dir().join("hostile").join("expected.json")).unwrap(),
    )
    .unwrap();
    assert!(list.len() >= 20);
    for h in list {
        let err = match load_pickle(dir().join("hostile").join(&h.file)) {
            Err(e) => e,
            Ok(v) => panic!("{}: accepted as {}", h.file, v.kind()),
        };
        let debug = format!("{err:?}");
        let variant = debug.split([' ', '(', '{']).next().unwrap_or("");
        assert!(
            h.error.split('|').any(|e| e == variant),
            "{}: expected {}, got {debug}",
            h.file,
            h.error
        );
        let msg = err.to_string();
        assert!(
            msg.contains(&h.contains),
            "{}: message {msg:?} lacks {:?}",
            h.file,
            h.contains
        );
    }
}

#[test]
fn every_truncation_of_a_real_pickle_is_an_error() {
    let good = std::fs::read(dir().join("py2_p2.pkl")).unwrap();
    let step = (good.len() / 300).max(1);
    for cut in (0..good.len()).step_by(step) {
        assert!(
            rig::pickle::unpickle(&good[..cut]).is_err(),
            "prefix of {cut} bytes accepted"
        );
    }
}
