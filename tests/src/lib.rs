//! Shared helpers for the integration, property and oracle tests of the workspace.
//!
//! Keep this small: one function per need, each documented. Locating fixtures is the main job:
//! committed fixtures live in `tests/fixtures/<set>/`, and `.ci/run` points the same tests at
//! freshly generated ones through an environment variable.
//!
//! ```
//! let dir = meshlam_tests::fixture_dir("topology", "MESHLAM_ORACLE_DIR");
//! assert!(dir.ends_with("topology") || std::env::var_os("MESHLAM_ORACLE_DIR").is_some());
//! ```
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

/// The root of the repository (the parent of the `tests` crate).
///
/// ```
/// assert!(meshlam_tests::repo_root().join("Cargo.toml").is_file());
/// ```
pub fn repo_root() -> PathBuf {
    let tests_crate = Path::new(env!("CARGO_MANIFEST_DIR"));
    tests_crate.parent().unwrap_or(tests_crate).to_path_buf()
}

/// The directory of the fixture set `set`: `$env_var` when that variable is set and not
/// empty, else `tests/fixtures/<set>` in this repository.
///
/// ```
/// let dir = meshlam_tests::fixture_dir("no-such-set", "MESHLAM_TESTS_UNSET_VARIABLE");
/// assert!(dir.ends_with("tests/fixtures/no-such-set"));
/// ```
pub fn fixture_dir(set: &str, env_var: &str) -> PathBuf {
    match std::env::var_os(env_var) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => repo_root().join("tests").join("fixtures").join(set),
    }
}

/// The files directly in `dir` whose names end with `suffix`, sorted by name.
///
/// Returns an error naming `dir` when it cannot be read.
///
/// ```
/// let root = meshlam_tests::repo_root();
/// let tomls = meshlam_tests::files_with_suffix(&root, "Cargo.toml").unwrap();
/// assert_eq!(tomls, vec![root.join("Cargo.toml")]);
/// ```
pub fn files_with_suffix(dir: &Path, suffix: &str) -> Result<Vec<PathBuf>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
        let matches = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(suffix));
        if matches && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

/// The hair-like deformation of a head (shared by the topology-correction oracle test and
/// the benchmarks): every vertex listed in `scalp` moves along its rest normal `n_v` (the
/// normalised sum of the cross products of its incident faces) by `0.05 w`, with
/// `w = t^2 (3 - 2 t)`, `t = clamp((y_v - y_min) / (0.3 (y_max - y_min)), 0, 1)` over the scalp's
/// y range; the other vertices stay. Sums run in the order numpy's `np.add.at` uses in
/// `tests/oracles/correct_oracle.py`, so both give the same positions.
///
/// ```
/// let (v, f) = meshcore::generate::icosphere(1);
/// let top: Vec<u32> = (0..v.len() as u32).filter(|&i| v[i as usize][1] > 0.0).collect();
/// let out = meshlam_tests::hair_like_deformation(&v, &f, &top);
/// // The highest scalp vertex moves out by 0.05 along its (outward) normal.
/// let i = top.iter().copied().max_by(|&a, &b| v[a as usize][1].total_cmp(&v[b as usize][1])).unwrap() as usize;
/// let r = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
/// assert!((r(out[i]) - r(v[i]) - 0.05).abs() < 1e-3);
/// // Vertices off the scalp stay.
/// let low = (0..v.len()).find(|&i| v[i][1] <= 0.0).unwrap();
/// assert_eq!(out[low], v[low]);
/// ```
pub fn hair_like_deformation(
    rest: &[[f64; 3]],
    faces: &[[u32; 3]],
    scalp: &[u32],
) -> Vec<[f64; 3]> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let face_normals: Vec<[f64; 3]> = faces
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| rest[i as usize]);
            let (u, w) = (sub(b, a), sub(c, a));
            [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ]
        })
        .collect();
    let mut normals = vec![[0.0f64; 3]; rest.len()];
    for k in 0..3 {
        for (t, n) in faces.iter().zip(&face_normals) {
            let acc = &mut normals[t[k] as usize];
            for c in 0..3 {
                acc[c] += n[c];
            }
        }
    }
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for &i in scalp {
        y_min = y_min.min(rest[i as usize][1]);
        y_max = y_max.max(rest[i as usize][1]);
    }
    let mut out = rest.to_vec();
    for &i in scalp {
        let i = i as usize;
        let n = normals[i];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let t = ((rest[i][1] - y_min) / (0.3 * (y_max - y_min))).clamp(0.0, 1.0);
        let w = t * t * (3.0 - 2.0 * t);
        for c in 0..3 {
            out[i][c] = rest[i][c] + 0.05 * w * (n[c] / len);
        }
    }
    out
}

/// Checks a provenance matrix `p` (output vertices x input vertices): its shape, every row
/// non-negative and summing to 1 within 1e-12, and, when `output` is given, `P V_in = V_out`
/// within `tol` times the input's largest coordinate (at least 1). The error names the first
/// row that fails.
///
/// ```
/// let p = sprs::CsMat::new((2, 2), vec![0, 1, 3], vec![0, 0, 1], vec![1.0, 0.5, 0.5]);
/// let input = [[0.0; 3], [2.0, 0.0, 0.0]];
/// let output = [[0.0; 3], [1.0, 0.0, 0.0]];
/// assert!(meshlam_tests::check_provenance_rows(&p, &input, Some(&output), 1e-12).is_ok());
/// let moved = [[0.0; 3], [1.5, 0.0, 0.0]];
/// assert!(meshlam_tests::check_provenance_rows(&p, &input, Some(&moved), 1e-12).is_err());
/// ```
pub fn check_provenance_rows(
    p: &sprs::CsMat<f64>,
    input: &[[f64; 3]],
    output: Option<&[[f64; 3]]>,
    tol: f64,
) -> Result<(), String> {
    if p.cols() != input.len() {
        return Err(format!(
            "{} columns for {} input vertices",
            p.cols(),
            input.len()
        ));
    }
    if let Some(out) = output
        && p.rows() != out.len()
    {
        return Err(format!(
            "{} rows for {} output vertices",
            p.rows(),
            out.len()
        ));
    }
    let scale = input
        .iter()
        .flat_map(|q| q.iter())
        .fold(1.0f64, |m, c| m.max(c.abs()));
    for (r, row) in p.outer_iterator().enumerate() {
        let sum: f64 = row.iter().map(|(_, w)| *w).sum();
        if (sum - 1.0).abs() >= 1e-12 {
            return Err(format!("row {r} sums to {sum}"));
        }
        if let Some((c, w)) = row.iter().find(|(_, w)| **w < 0.0) {
            return Err(format!("row {r} has the negative weight {w} at column {c}"));
        }
        let Some(out) = output else { continue };
        let mut q = [0.0; 3];
        for (c, w) in row.iter() {
            for k in 0..3 {
                q[k] += w * input[c][k];
            }
        }
        if (0..3).any(|k| (q[k] - out[r][k]).abs() > tol * scale) {
            return Err(format!("V_out != P V_in at row {r}: {q:?} vs {:?}", out[r]));
        }
    }
    Ok(())
}

/// Fails with every problem listed, under the heading `what`; passes when there are none.
/// Oracle tests collect all mismatches first, so one run shows them all.
///
/// ```
/// meshlam_tests::fail_if_any("nothing", Vec::new());
/// ```
pub fn fail_if_any(what: &str, problems: Vec<String>) {
    assert!(
        problems.is_empty(),
        "{what}: {} mismatch(es):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// Readers for the values in the oracle scripts' JSON fixtures. Each panics naming the value it
/// could not read: for a test, a malformed fixture is a failure.
///
/// ```
/// use meshlam_tests::json::{count, float_string, u32_list};
/// let v: serde_json::Value = serde_json::from_str(r#"["0.1", "nan", 3, [1, 2]]"#).unwrap();
/// assert_eq!(float_string(&v[0]), 0.1);
/// assert!(float_string(&v[1]).is_nan());
/// assert_eq!(count(&v[2]), 3);
/// assert_eq!(u32_list(&v[3]), vec![1, 2]);
/// ```
pub mod json {
    use serde_json::Value;

    /// A float the script wrote as a string, so it parses exactly ("nan" and "inf" too).
    pub fn float_string(v: &Value) -> f64 {
        let s = v
            .as_str()
            .unwrap_or_else(|| panic!("expected a float string, got {v}"));
        s.parse()
            .unwrap_or_else(|_| panic!("unexpected float string {s:?}"))
    }

    /// A non-negative integer.
    pub fn count(v: &Value) -> usize {
        v.as_u64()
            .unwrap_or_else(|| panic!("expected a count, got {v}")) as usize
    }

    /// A list of non-negative integers.
    pub fn u32_list(v: &Value) -> Vec<u32> {
        v.as_array()
            .unwrap_or_else(|| panic!("expected a list, got {v}"))
            .iter()
            .map(|x| count(x) as u32)
            .collect()
    }
}

/// A deterministic source of noise: each call returns the next number of the
/// [`SplitMix64`](meshcore::random::SplitMix64) stream from `seed`, uniform in `[-1, 1)`.
///
/// ```
/// let mut noise = meshlam_tests::uniform_noise(7);
/// let x: Vec<f64> = (0..1000).map(|_| noise()).collect();
/// assert!(x.iter().all(|v| (-1.0..1.0).contains(v)));
/// assert_ne!(x[0], x[1]);
/// ```
pub fn uniform_noise(seed: u64) -> impl FnMut() -> f64 {
    let mut stream = meshcore::random::SplitMix64::new(seed);
    move || stream.symmetric(1.0)
}
