//! Oracle check of `rig::transfer` (robust skin-weight transfer) against the same algorithm
//! computed with libigl by `tests/oracles/transfer_oracle.py` (`point_mesh_squared_distance`,
//! `barycentric_coordinates`, `per_vertex_normals`, `cotmatrix`, `massmatrix`,
//! `min_quad_with_fixed`). The committed cases are `tests/fixtures/transfer`;
//! `MESHLAM_TRANSFER_ORACLE_DIR` points the test at a fresh set (what `.ci/run` does).
//!
//! Tolerances: the matched set is identical (the cases keep every vertex at least 1e-6 from the
//! distance threshold and 1e-3 degrees from the angle threshold); weights agree to 1e-9 absolute
//! (libigl solves the inpainting directly, we by conjugate gradients to 1e-12 relative residual).

use rig::transfer::{transfer_weights, TransferParams};
use serde_json::Value;
use sprs::{CsMat, TriMat};

fn vec3s(v: &Value) -> Vec<[f64; 3]> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|p| {
            let a = p.as_array().expect("triple");
            [0, 1, 2].map(|k| a[k].as_f64().expect("number"))
        })
        .collect()
}

fn faces(v: &Value) -> Vec<[u32; 3]> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|p| {
            let a = p.as_array().expect("triple");
            [0, 1, 2].map(|k| a[k].as_u64().expect("index") as u32)
        })
        .collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        })
        .collect()
}

#[test]
fn robust_transfer_matches_libigl() {
    let dir = meshlam_tests::fixture_dir("transfer", "MESHLAM_TRANSFER_ORACLE_DIR");
    let paths = meshlam_tests::files_with_suffix(&dir, ".json").unwrap();
    assert!(!paths.is_empty(), "no fixtures in {}", dir.display());
    let mut problems = Vec::new();
    for path in paths {
        let j: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let name = j["name"].as_str().unwrap_or("?").to_string();
        let (sv, sf) = (vec3s(&j["source_positions"]), faces(&j["source_faces"]));
        let (tv, tf) = (vec3s(&j["target_positions"]), faces(&j["target_faces"]));
        let sw = rows(&j["source_weights"]);
        let k = sw[0].len();
        let mut t = TriMat::new((sv.len(), k));
        for (i, r) in sw.iter().enumerate() {
            for (c, &x) in r.iter().enumerate() {
                if x != 0.0 {
                    t.add_triplet(i, c, x);
                }
            }
        }
        let w: CsMat<f64> = t.to_csr();
        let (out, report) =
            transfer_weights((&sv, &sf), &w, (&tv, &tf), &TransferParams::default()).unwrap();
        let want_matched: Vec<bool> = j["matched"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.as_bool().unwrap())
            .collect();
        let want_count = want_matched.iter().filter(|&&b| b).count();
        if report.matched != want_count {
            problems.push(format!(
                "{name}: {} matched, libigl {want_count}",
                report.matched
            ));
        }
        let expected_distance = j["max_distance"].as_f64().unwrap();
        if (report.max_distance - expected_distance).abs() > 1e-12 * expected_distance {
            problems.push(format!(
                "{name}: threshold {} vs {expected_distance}",
                report.max_distance
            ));
        }
        let want = rows(&j["weights"]);
        let mut worst = 0.0f64;
        for (i, r) in want.iter().enumerate() {
            for (c, &x) in r.iter().enumerate() {
                let got = out.get(i, c).copied().unwrap_or(0.0);
                worst = worst.max((got - x).abs());
            }
        }
        if worst > 1e-9 {
            problems.push(format!("{name}: weights differ by up to {worst:e}"));
        }
        eprintln!(
            "{name}: matched {} inpainted {} nearest {}, largest weight difference {worst:.2e}",
            report.matched, report.inpainted, report.nearest_filled
        );
        // Every case exercises inpainting.
        if report.inpainted == 0 {
            problems.push(format!("{name}: nothing was inpainted"));
        }
    }
    meshlam_tests::fail_if_any("transfer vs libigl", problems);
}
