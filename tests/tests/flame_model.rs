//! FLAME pickles and side files -> `HeadModel`, and the open npz layout, on the synthetic files of
//! tests/oracles/flame_synthetic.py (`MESHLAM_FLAME_SYNTH` overrides the committed set).

use netbridge::model_io::{
    load_model, load_model_with, model_from_npz, model_to_npz, ModelIoError, SideFiles,
};
use netbridge::tensor::{read_npz, Array, TensorError};
use rig::flame::{load_flame_pickle, FlameError, FlameOptions};
use rig::model::HeadModel;
use std::path::PathBuf;

fn dir() -> PathBuf {
    meshlam_tests::fixture_dir("flame/synthetic", "MESHLAM_FLAME_SYNTH")
}

fn spec(name: &str) -> String {
    dir().join(name).display().to_string()
}

fn dense(m: &netbridge::tensor::sprs::CsMat<f64>) -> Vec<f64> {
    let mut out = vec![0.0; m.rows() * m.cols()];
    for (v, (r, c)) in m.iter() {
        out[r * m.cols() + c] += *v;
    }
    out
}

/// Every part of two models equal (bases compared as f64 values).
fn assert_same(a: &HeadModel, b: &HeadModel) {
    assert_eq!(a.template(), b.template());
    assert_eq!(a.faces(), b.faces());
    assert_eq!(a.parents(), b.parents());
    assert_eq!(a.shape_basis().to_f64_vec(), b.shape_basis().to_f64_vec());
    assert_eq!(
        a.expression_basis().to_f64_vec(),
        b.expression_basis().to_f64_vec()
    );
    assert_eq!(a.pose_basis().to_f64_vec(), b.pose_basis().to_f64_vec());
    assert_eq!(dense(a.joint_regressor()), dense(b.joint_regressor()));
    assert_eq!(dense(a.skin_weights()), dense(b.skin_weights()));
    assert_eq!(a.uvs(), b.uvs());
    assert_eq!(a.regions(), b.regions());
    assert_eq!(a.eyelids(), b.eyelids());
}

#[test]
fn flame_pickle_maps_onto_the_model_exactly() {
    let e = read_npz(dir().join("model_expected.npz")).unwrap();
    let f64s = |k: &str| e.require(k).unwrap().to_f64_vec().unwrap();
    let m = load_flame_pickle(dir().join("py2_p2.pkl"), &FlameOptions::default()).unwrap();
    let n = m.n_vertices();
    assert_eq!((m.n_shape(), m.n_expression(), m.n_joints()), (300, 100, 5));
    assert_eq!(
        m.template().iter().flatten().copied().collect::<Vec<_>>(),
        f64s("v_template")
    );
    // shapedirs (N, 3, 400): the first 300 columns of each row are identity, the rest expression.
    let sd = f64s("shapedirs");
    let (s, x) = (
        m.shape_basis().to_f64_vec(),
        m.expression_basis().to_f64_vec(),
    );
    for r in 0..3 * n {
        assert_eq!(&s[r * 300..(r + 1) * 300], &sd[r * 400..r * 400 + 300]);
        assert_eq!(
            &x[r * 100..(r + 1) * 100],
            &sd[r * 400 + 300..(r + 1) * 400]
        );
    }
    assert_eq!(m.pose_basis().to_f64_vec(), f64s("posedirs"));
    assert_eq!(dense(m.joint_regressor()), f64s("J_regressor"));
    assert_eq!(dense(m.skin_weights()), f64s("weights"));
    assert_eq!(m.parents(), &[None, Some(0), Some(1), Some(1), Some(1)]);
    let f: Vec<u32> = m.faces().iter().flatten().copied().collect();
    let ef: Vec<u32> = e.require("f").unwrap().to_vec::<u32>().unwrap();
    assert_eq!(f, ef);
}

#[test]
fn every_pickle_variant_gives_the_same_model() {
    let a = load_model(&spec("py2_p2.pkl")).unwrap();
    for v in ["py3_p2.pkl", "py3_p4.pkl", "py3_p5.pkl"] {
        assert_same(&a, &load_model(&spec(v)).unwrap());
    }
}

#[test]
fn side_files_and_open_layout_round_trip() {
    let side = SideFiles {
        masks: Some(dir().join("masks.pkl")),
        uvs: Some(dir().join("texture.npz")),
        eyelids: Some((dir().join("l_eyelid.npy"), dir().join("r_eyelid.npy"))),
    };
    let m = load_model_with(&spec("py2_p2.pkl"), &side).unwrap();
    let masks = read_npz(dir().join("masks_expected.npz")).unwrap();
    assert_eq!(m.regions().len(), masks.len());
    for (k, v) in masks.iter() {
        let want: Vec<u32> = v.to_i64_vec().unwrap().iter().map(|&x| x as u32).collect();
        assert_eq!(m.region(k).unwrap(), want.as_slice(), "region {k}");
    }
    // FLAME's lips mask repeats an index; it is kept.
    let lips = m.region("lips").unwrap();
    assert_eq!(lips.first(), lips.last());
    let tex = read_npz(dir().join("texture.npz")).unwrap();
    let uv = m.uvs().unwrap();
    let vt: Vec<f64> = uv.coords.iter().flatten().copied().collect();
    assert_eq!(vt, tex.require("vt").unwrap().to_f64_vec().unwrap());
    let ft: Vec<i64> = uv.faces.iter().flatten().map(|&i| i64::from(i)).collect();
    assert_eq!(ft, tex.require("ft").unwrap().to_i64_vec().unwrap());
    let l = netbridge::tensor::read_npy(dir().join("l_eyelid.npy")).unwrap();
    let left: Vec<f64> = m
        .eyelids()
        .unwrap()
        .left
        .iter()
        .flatten()
        .copied()
        .collect();
    assert_eq!(left, l.to_f64_vec().unwrap());

    let z = model_to_npz(&m, "m.npz");
    // FLAME's key names and shapes.
    let n = m.n_vertices();
    assert_eq!(z.require("shapedirs").unwrap().shape(), &[n, 3, 400]);
    assert_eq!(z.require("posedirs").unwrap().shape(), &[n, 3, 36]);
    assert_eq!(z.require("J_regressor").unwrap().shape(), &[5, n]);
    assert_eq!(z.require("weights").unwrap().shape(), &[n, 5]);
    assert_eq!(
        z.require("kintree_table").unwrap().to_i64_vec().unwrap(),
        vec![4_294_967_295, 0, 1, 1, 1, 0, 1, 2, 3, 4]
    );
    let bytes =
        netbridge::tensor::write_npz_bytes(&z, netbridge::tensor::Compression::Stored).unwrap();
    let back =
        model_from_npz(&netbridge::tensor::read_npz_bytes(&bytes, "m.npz").unwrap()).unwrap();
    assert_same(&m, &back);
}

#[test]
fn builtin_head_round_trips_through_the_open_layout() {
    let m = load_model("builtin").unwrap();
    let z = model_to_npz(&m, "builtin.npz");
    // FLAME code splits shapedirs at column 300: the identity block is zero-padded to 300 and the
    // expression components follow it.
    let (s, e) = (m.n_shape(), m.n_expression());
    assert!(s < 300 && e > 0);
    let sd = z.require("shapedirs").unwrap();
    assert_eq!(sd.shape(), &[m.n_vertices(), 3, 300 + e]);
    let values = sd.to_f64_vec().unwrap();
    let (ids, exprs) = (
        m.shape_basis().to_f64_vec(),
        m.expression_basis().to_f64_vec(),
    );
    for (r, row) in values.chunks_exact(300 + e).enumerate() {
        assert_eq!(&row[..s], &ids[r * s..(r + 1) * s]);
        assert!(row[s..300].iter().all(|&x| x == 0.0), "row {r} padding");
        assert_eq!(&row[300..], &exprs[r * e..(r + 1) * e]);
    }
    let back = model_from_npz(&z).unwrap();
    assert_eq!(
        (back.n_shape(), back.n_expression()),
        (m.n_shape(), m.n_expression())
    );
    assert_same(&m, &back);
}

#[test]
fn broken_model_files_are_refused_naming_the_key() {
    let m = load_model(&spec("py2_p2.pkl")).unwrap();
    let full = model_to_npz(&m, "m.npz");
    // A missing key.
    let mut z = netbridge::tensor::Tensors::new("m.npz");
    for (k, a) in full.iter().filter(|(k, _)| *k != "weights") {
        z.insert(k, a.clone());
    }
    match model_from_npz(&z) {
        Err(ModelIoError::Tensor(TensorError::MissingKey { key, .. })) => {
            assert_eq!(key, "weights")
        }
        other => panic!("{other:?}"),
    }
    // A wrong shape names the entry.
    let mut z = full.clone();
    z.insert(
        "posedirs",
        Array::from_vec(&[2, 3], vec![0.0f64; 6]).unwrap(),
    );
    let err = model_from_npz(&z).unwrap_err().to_string();
    assert!(err.contains("m.npz:posedirs"), "{err}");
    // A parent after its child.
    let mut z = full.clone();
    z.insert(
        "kintree_table",
        Array::from_vec(&[2, 5], vec![4_294_967_295i64, 0, 3, 1, 1, 0, 1, 2, 3, 4]).unwrap(),
    );
    let err = model_from_npz(&z).unwrap_err().to_string();
    assert!(err.contains("joint 2 has parent 3"), "{err}");
    // Skin weights that do not sum to one.
    let mut z = full.clone();
    let mut w = full.require("weights").unwrap().to_f64_vec().unwrap();
    w[0] += 0.5;
    z.insert("weights", Array::from_vec(&[m.n_vertices(), 5], w).unwrap());
    let err = model_from_npz(&z).unwrap_err().to_string();
    assert!(err.contains("vertex 0"), "{err}");
    // Not a model spec.
    assert!(matches!(
        load_model("head.obj"),
        Err(ModelIoError::UnknownSpec(_))
    ));
}

#[test]
fn flame_dict_errors_name_the_key() {
    use rig::pickle::{unpickle, Value};
    // pickle.dumps({'v_template': 1}, protocol=2)
    let b = b"\x80\x02}q\x00X\n\x00\x00\x00v_templateq\x01K\x01s.";
    let v = unpickle(b).unwrap();
    match rig::flame::flame_parts(&v, &FlameOptions::default()) {
        Err(FlameError::BadEntry { key, .. }) => assert_eq!(key, "v_template"),
        other => panic!("{other:?}"),
    }
    let v = Value::List(vec![]);
    assert!(matches!(
        rig::flame::flame_parts(&v, &FlameOptions::default()),
        Err(FlameError::NotADict { found: "list" })
    ));
    // A J that disagrees with J_regressor @ v_template is refused.
    let opts = FlameOptions {
        joint_tolerance: -1.0,
        ..Default::default()
    };
    let err = load_flame_pickle(dir().join("py2_p2.pkl"), &opts).unwrap_err();
    assert!(
        matches!(err, FlameError::BadEntry { ref key, .. } if key == "J"),
        "{err}"
    );
}
