//! FLAME's side files on the commands that take a MODEL, the refusal of a model without part
//! regions, and the clipping warnings, through the binary on the synthetic FLAME pickle of
//! `tests/fixtures/flame/synthetic` (6 vertices, 300 + 100 components, no regions inside; its
//! masks, UVs and eyelids in side files).

use netbridge::tensor::{write_npy, write_npz, Array, Compression, Tensors};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A directory removed with everything in it when dropped.
struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp_dir(name: &str) -> TempDir {
    let dir = std::env::temp_dir().join(format!("meshlam-side-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures/flame/synthetic")
        .join(name)
        .display()
        .to_string()
}

/// Runs the binary: (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_meshlam"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Offsets of 6 cm along y on every vertex of the 6-vertex model.
fn offsets(dir: &Path) -> String {
    let p = dir.join("d.npy");
    let d: Vec<f64> = (0..6).flat_map(|_| [0.0, 0.06, 0.0]).collect();
    write_npy(&p, &Array::from_vec(&[6, 3], d).unwrap()).unwrap();
    p.display().to_string()
}

#[test]
fn a_model_without_regions_is_refused_with_the_three_ways_out() {
    let dir = temp_dir("refused");
    let d = offsets(&dir.0);
    let pkl = fixture("py2_p2.pkl");
    let out = dir.0.join("r.npz").display().to_string();
    let glb = dir.0.join("a.glb").display().to_string();
    for args in [
        vec!["rerig", &pkl, "--offsets", &d, "--out", &out],
        vec!["avatar", &pkl, "--offsets", &d, "--out", &glb],
    ] {
        let (code, _, err) = run(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        for needle in [
            "has no part regions",
            "--masks",
            "--limits",
            "--uniform-limit",
        ] {
            assert!(err.contains(needle), "{args:?}: {err}");
        }
        assert!(!Path::new(&out).exists() && !Path::new(&glb).exists());
    }
}

#[test]
fn masks_or_a_uniform_limit_let_the_loop_run_and_heavy_clipping_is_reported() {
    let dir = temp_dir("warnings");
    let d = offsets(&dir.0);
    let pkl = fixture("py2_p2.pkl");
    let masks = fixture("masks.pkl");
    let out = dir.0.join("r.npz").display().to_string();
    // With the masks: the parts exist, and 6 cm is over the face limit on the face vertices.
    let (code, _, err) = run(&[
        "rerig",
        &pkl,
        "--masks",
        &masks,
        "--offsets",
        &d,
        "--max-edge",
        "10",
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning: iteration 1: part"), "{err}");
    assert!(err.contains("clipped at"), "{err}");
    // One uniform limit: every vertex in the default part, all six clipped; in JSON the
    // warning is in the report and not on standard error.
    let (code, json, err) = run(&[
        "rerig",
        &pkl,
        "--uniform-limit",
        "0.01",
        "--offsets",
        &d,
        "--max-edge",
        "10",
        "--out",
        &out,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    let w = w[0].as_str().unwrap();
    assert!(
        w.contains("\"face\": 6 of 6 vertices clipped at 0.01"),
        "{w}"
    );
    assert!(w.contains("0.0600"), "{w}");
    // Under the limit nothing is reported.
    let (code, json, err) = run(&[
        "rerig",
        &pkl,
        "--uniform-limit",
        "0.1",
        "--offsets",
        &d,
        "--max-edge",
        "10",
        "--out",
        &out,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["warnings"], serde_json::json!([]));
    // --uniform-limit and --limits exclude each other; a bad limit is refused.
    let (code, _, err) = run(&[
        "rerig",
        &pkl,
        "--uniform-limit=-1",
        "--offsets",
        &d,
        "--out",
        &out,
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--uniform-limit"), "{err}");
    let limits = dir.0.join("l.json");
    std::fs::write(&limits, r#"{"groups": []}"#).unwrap();
    let (code, _, err) = run(&[
        "rerig",
        &pkl,
        "--uniform-limit",
        "0.1",
        "--limits",
        limits.to_str().unwrap(),
        "--offsets",
        &d,
        "--out",
        &out,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
}

#[test]
fn side_files_reach_the_model_on_every_command() {
    let dir = temp_dir("side");
    let pkl = fixture("py2_p2.pkl");
    let (l, r) = (fixture("l_eyelid.npy"), fixture("r_eyelid.npy"));
    // pose: eyelid coefficients need the eyelid blendshapes.
    let params = dir.0.join("p.npz");
    let mut z = Tensors::new("p.npz");
    z.insert("eyelids", Array::from_vec(&[2], vec![1.0f64, 0.0]).unwrap());
    write_npz(&params, &z, Compression::Stored).unwrap();
    let params = params.display().to_string();
    let posed = dir.0.join("p.npy").display().to_string();
    let (code, _, err) = run(&["pose", &pkl, "--params", &params, "--out", &posed]);
    assert_eq!(code, 1);
    assert!(err.contains("eyelid"), "{err}");
    let (code, _, err) = run(&[
        "pose",
        &pkl,
        "--eyelids",
        &l,
        &r,
        "--params",
        &params,
        "--out",
        &posed,
    ]);
    assert_eq!(code, 0, "{err}");
    // convert-model: --uvs, and --texture as the same option.
    for flag in ["--uvs", "--texture"] {
        let out = dir.0.join("m.npz").display().to_string();
        let (code, text, err) = run(&[
            "convert-model",
            &pkl,
            &out,
            "--masks",
            &fixture("masks.pkl"),
            flag,
            &fixture("texture.npz"),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(text.contains("7 regions, UVs"), "{text}");
    }
    // An OBJ has no side files to take.
    let obj = dir.0.join("t.obj");
    std::fs::write(&obj, "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n").unwrap();
    let cam = dir.0.join("cam.json");
    std::fs::write(
        &cam,
        r#"{"width": 8, "height": 8, "fx": 8, "fy": 8, "cx": 4, "cy": 4,
            "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 0]}"#,
    )
    .unwrap();
    let (code, _, err) = run(&[
        "rasterize",
        obj.to_str().unwrap(),
        "--masks",
        &fixture("masks.pkl"),
        "--camera",
        cam.to_str().unwrap(),
        "--out",
        dir.0.join("r.npz").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("apply to a model, not to an OBJ"), "{err}");
    // Every command that takes a MODEL lists the three options.
    for cmd in [
        "rerig",
        "avatar",
        "transfer",
        "pose",
        "rasterize",
        "render",
        "unwrap",
    ] {
        let (code, help, _) = run(&[cmd, "--help"]);
        assert_eq!(code, 0);
        for flag in ["--masks", "--uvs", "--eyelids"] {
            assert!(help.contains(flag), "{cmd} --help lacks {flag}");
        }
    }
}

#[test]
fn a_limits_file_naming_a_region_the_model_lacks_is_refused() {
    let dir = temp_dir("regions");
    let d = dir.0.join("d.npy");
    let n = rig::procedural::builtin_head().n_vertices();
    write_npy(&d, &Array::from_vec(&[n, 3], vec![0.0f64; 3 * n]).unwrap()).unwrap();
    let out = dir.0.join("r.npz").display().to_string();
    for region in ["nose_tip", ""] {
        let limits = dir.0.join("l.json");
        std::fs::write(
            &limits,
            format!(r#"{{"groups": [{{"name": "x", "regions": ["{region}"], "limit": 0.01}}]}}"#),
        )
        .unwrap();
        let (code, _, err) = run(&[
            "rerig",
            "builtin",
            "--limits",
            limits.to_str().unwrap(),
            "--offsets",
            d.to_str().unwrap(),
            "--out",
            &out,
        ]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(&format!("names region {region:?}")), "{err}");
        assert!(err.contains("scalp"), "{err}");
    }
}
