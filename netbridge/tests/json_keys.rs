//! The keys of every `--json` report of the `meshlam` binary (and of the commands that always
//! print JSON: `closest`, `operator`, `bench`), compared with the committed list
//! `tests/json_keys.txt`: a renamed, dropped or added key fails here first.
//!
//! Each line of the list is `COMMAND<TAB>PATH`, where `PATH` names a key with its parents
//! (`correction.splits`) and `[]` marks the elements of an array (`steps[].iteration`); the keys
//! of array elements are the union over the elements. After an intended change of the reports,
//! regenerate the list with
//! `cargo test -p netbridge --test json_keys -- --ignored write_the_expected_keys` and review its
//! diff; with `MESHLAM_BIN` set, the generator runs that binary instead of this build's (the
//! committed list was written from the binary before the reports became typed structs).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The committed list.
const EXPECTED: &str = "tests/json_keys.txt";

/// A directory removed with everything in it when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("meshlam-json-keys-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `bin ARGS`, requires success and returns the one JSON object it printed.
fn json_of(bin: &Path, args: &[&str]) -> serde_json::Value {
    let out = Command::new(bin).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "meshlam {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("meshlam {args:?}: not JSON ({e})"))
}

/// Every key path of `v` under `prefix` (see the module doc).
fn key_paths(v: &serde_json::Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, child) in map {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                out.insert(path.clone());
                key_paths(child, &path, out);
            }
        }
        serde_json::Value::Array(items) => {
            for item in items {
                key_paths(item, &format!("{prefix}[]"), out);
            }
        }
        _ => {}
    }
}

/// A mesh with one defect of every class the reports list in `details` (an out-of-range index,
/// a repeated vertex, a flat face, a duplicate, a flipped neighbour, an unused vertex, a
/// non-manifold edge and vertex).
const DEFECTIVE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\nv 9 9 9\n\
v 0 0 1\nv 0 0 -1\nv 3 3 0\nv 4 3 0\nv 3 4 0\nv 5 5 0\nv 6 5 0\n\
f 1 2 3\nf 3 2 4\nf 1 2 3\nf 2 1 7\nf 1 2 8\nf 1 2 99\nf 1 1 2\nf 1 2 5\n\
f 9 10 11\nf 11 10 12\nf 11 12 13\nf 11 4 3\n";

/// A strip of two triangles whose edges are long for `--max-edge 0.3`.
const STRIP_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n\
f 1/1 2/2 3/3\nf 3/3 2/2 4/4\n";

/// The reports of every command of `bin` with `--json` on small inputs, keyed by the command's
/// name.
fn reports(bin: &Path) -> Vec<(&'static str, serde_json::Value)> {
    let dir = TempDir::new("reports");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let defective = s(&dir.write("defective.obj", DEFECTIVE_OBJ));
    let strip = s(&dir.write("strip.obj", STRIP_OBJ));
    let lock = s(&dir.write("lock.txt", "0\n"));
    let camera = s(&dir.write(
        "cam.json",
        r#"{"fx": 300, "fy": 300, "cx": 32, "cy": 32, "width": 64, "height": 64,
            "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 0, 0.6]}"#,
    ));
    let head = rig::procedural::builtin_head();
    let d = rig::synthetic::hair_offsets(head, 0.04);
    let flat: Vec<f64> = d.iter().flatten().copied().collect();
    let offsets = dir.path("d.npy");
    netbridge::tensor::write_npy(
        &offsets,
        &netbridge::tensor::Array::from_vec(&[d.len(), 3], flat).unwrap(),
    )
    .unwrap();
    let offsets = s(&offsets);
    let out = |name: &str| s(&dir.path(name));
    let template = out("template.obj");
    let render = out("render.png");
    let mut r = vec![
        ("inspect", json_of(bin, &["inspect", "--json", &defective])),
        (
            "repair",
            json_of(bin, &["repair", "--json", &defective, &out("repaired.obj")]),
        ),
        (
            "correct",
            json_of(
                bin,
                &[
                    "correct",
                    "--json",
                    &strip,
                    &out("corrected.obj"),
                    "--max-edge",
                    "0.3",
                    "--reference",
                    &strip,
                    "--lock",
                    &lock,
                    "--provenance",
                    &out("p.npz"),
                ],
            ),
        ),
        (
            "remesh",
            json_of(
                bin,
                &[
                    "remesh",
                    "--json",
                    &strip,
                    &out("remeshed.obj"),
                    "--target-edge",
                    "0.3",
                    "--iterations",
                    "2",
                    "--adaptive",
                    "--provenance",
                    &out("q.npz"),
                ],
            ),
        ),
        (
            "rerig",
            json_of(
                bin,
                &[
                    "rerig",
                    "builtin",
                    "--json",
                    "--offsets",
                    &offsets,
                    "--iterations",
                    "1",
                    "--out",
                    &out("rig.npz"),
                    "--mesh",
                    &template,
                ],
            ),
        ),
        (
            "avatar",
            json_of(
                bin,
                &[
                    "avatar",
                    "builtin",
                    "--json",
                    "--offsets",
                    &offsets,
                    "--iterations",
                    "1",
                    "--out",
                    &out("avatar.glb"),
                    "--rig",
                    &out("avatar-rig.npz"),
                ],
            ),
        ),
        (
            "demo",
            json_of(
                bin,
                &[
                    "demo",
                    "--json",
                    "--texture-size",
                    "32",
                    "--out",
                    &out("demo.glb"),
                ],
            ),
        ),
        (
            "transfer",
            json_of(
                bin,
                &[
                    "transfer",
                    "builtin",
                    &template,
                    "--json",
                    "--out",
                    &out("transferred.npz"),
                ],
            ),
        ),
        (
            "rasterize",
            json_of(
                bin,
                &[
                    "rasterize",
                    "builtin",
                    "--json",
                    "--camera",
                    &camera,
                    "--out",
                    &out("raster.npz"),
                ],
            ),
        ),
        (
            "render",
            json_of(
                bin,
                &[
                    "render", "builtin", "--json", "--camera", &camera, "--out", &render,
                ],
            ),
        ),
    ];
    r.push((
        "unwrap",
        json_of(
            bin,
            &[
                "unwrap",
                "builtin",
                "--json",
                "--image",
                &render,
                "--camera",
                &camera,
                "--size",
                "64",
                "--out",
                &out("tex.png"),
                "--mask",
                &out("mask.png"),
            ],
        ),
    ));
    let points = dir.path("points.npy");
    netbridge::tensor::write_npy(
        &points,
        &netbridge::tensor::Array::from_vec(&[2, 3], vec![0.2, 0.2, 1.0, 2.0, 2.0, 2.0]).unwrap(),
    )
    .unwrap();
    r.push((
        "closest",
        json_of(
            bin,
            &[
                "closest",
                &strip,
                "--points",
                &s(&points),
                "--out",
                &out("closest.npz"),
            ],
        ),
    ));
    r.push((
        "operator",
        json_of(
            bin,
            &[
                "operator",
                &strip,
                "--kind",
                "cotan-intrinsic",
                "--out",
                &out("l.npz"),
            ],
        ),
    ));
    r.push((
        "bench",
        json_of(bin, &["bench", "build", &strip, "--repeat", "1"]),
    ));
    r
}

/// The lines of the list for the reports of `bin`.
fn actual_lines(bin: &Path) -> BTreeSet<String> {
    let mut lines = BTreeSet::new();
    for (command, v) in reports(bin) {
        let mut keys = BTreeSet::new();
        key_paths(&v, "", &mut keys);
        assert!(!keys.is_empty(), "{command}: no keys");
        lines.extend(keys.into_iter().map(|k| format!("{command}\t{k}")));
    }
    lines
}

#[test]
fn every_json_report_has_the_committed_keys() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(EXPECTED)).unwrap();
    let expected: BTreeSet<String> = text.lines().map(str::to_string).collect();
    let actual = actual_lines(Path::new(env!("CARGO_BIN_EXE_meshlam")));
    let missing: Vec<_> = expected.difference(&actual).collect();
    let extra: Vec<_> = actual.difference(&expected).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "keys missing from the reports: {missing:#?}\nkeys not in {EXPECTED}: {extra:#?}"
    );
}

/// Writes the list from the reports of the binary as it is (see the module doc).
#[test]
#[ignore = "writes tests/json_keys.txt; run by hand after an intended change of the reports"]
fn write_the_expected_keys() {
    let bin = std::env::var_os("MESHLAM_BIN").map_or_else(
        || PathBuf::from(env!("CARGO_BIN_EXE_meshlam")),
        PathBuf::from,
    );
    let mut text = String::new();
    for line in actual_lines(&bin) {
        text.push_str(&line);
        text.push('\n');
    }
    std::fs::write(Path::new(env!("CARGO_MANIFEST_DIR")).join(EXPECTED), text).unwrap();
}
