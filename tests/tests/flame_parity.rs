//! LBS parity on the synthetic FLAME model: `rig::lbs::forward` (f64) on the model loaded from
//! the Python-2-style pickle equals the float64 numpy reference of tests/oracles/flame_parity.py
//! within 1e-10, and the float32 body-models package within 1e-5. Fixtures: `MESHLAM_FLAME_SYNTH`
//! (model) and `MESHLAM_FLAME_PARITY` (params and expected vertices) override the committed sets.

use netbridge::tensor::{read_npy, read_npz};
use rig::lbs::{forward, Frame, Params};

fn max_diff(ours: &[[f64; 3]], expected: &[f64]) -> f64 {
    assert_eq!(ours.len() * 3, expected.len());
    ours.iter()
        .flatten()
        .zip(expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn posed_vertices_match_numpy_and_body_models() {
    let synth = meshlam_tests::fixture_dir("flame/synthetic", "MESHLAM_FLAME_SYNTH");
    let parity = meshlam_tests::fixture_dir("flame/parity", "MESHLAM_FLAME_PARITY");
    // A live parity set carries its own (FLAME-size) model.
    let pkl = if parity.join("py2_p2.pkl").is_file() {
        parity.join("py2_p2.pkl")
    } else {
        synth.join("py2_p2.pkl")
    };
    let model = netbridge::model_io::load_model(pkl.to_str().unwrap()).unwrap();
    let p = read_npz(parity.join("params.npz")).unwrap();
    let get = |k: &str| p.require(k).unwrap().to_f64_vec().unwrap();
    let (shape, expr, pose, tr) = (
        get("shape"),
        get("expression"),
        get("pose"),
        get("translation"),
    );
    let batch = p.require("pose").unwrap().shape()[0];
    let numpy = read_npy(parity.join("expected_numpy.npy"))
        .unwrap()
        .to_f64_vec()
        .unwrap();
    let bm = read_npy(parity.join("expected_body_models.npy"))
        .unwrap()
        .to_f64_vec()
        .unwrap();
    let n = model.n_vertices();
    assert_eq!(numpy.len(), batch * n * 3);
    for b in 0..batch {
        let params = Params {
            shape: shape[b * 300..(b + 1) * 300].to_vec(),
            frame: Frame {
                expression: expr[b * 100..(b + 1) * 100].to_vec(),
                pose: pose[b * 15..(b + 1) * 15].to_vec(),
                translation: [tr[3 * b], tr[3 * b + 1], tr[3 * b + 2]],
                eyelids: [0.0; 2],
            },
        };
        let posed = forward::<f64>(&model, &params).unwrap();
        let range = b * n * 3..(b + 1) * n * 3;
        let d = max_diff(&posed.vertices, &numpy[range.clone()]);
        eprintln!("set {b}: max |ours - numpy f64| = {d:e}");
        assert!(d <= 1e-10, "set {b}: max diff {d:e} vs numpy f64");
        let d = max_diff(&posed.vertices, &bm[range]);
        eprintln!("set {b}: max |ours - body-models f32| = {d:e}");
        assert!(d <= 1e-5, "set {b}: max diff {d:e} vs body-models");
    }
}
