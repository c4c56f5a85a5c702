//! Oracle checks of `meshcore::ops` and `meshcore::spatial` against libigl.
//!
//! `tests/oracles/operators_oracle.py` writes one `NAME.json` per corpus mesh with libigl's
//! `cotmatrix`, `intrinsic_delaunay_cotmatrix`, `massmatrix` (barycentric, Voronoi),
//! `doublearea`, `internal_angles`, `gaussian_curvature`, `per_face_normals`,
//! `per_vertex_normals` (uniform, area, angle) and `point_mesh_squared_distance` on random
//! queries. The committed set is `tests/fixtures/operators`; `MESHLAM_OPERATORS_ORACLE_DIR`
//! points these tests at a fresh one (what `.ci/run` does, with the FLAME template when
//! `FLAME_TEMPLATE_OBJ` is set).
//!
//! Tolerances: matrix entries, masses, double areas and squared distances agree to 1e-12
//! relative; an entry that is (near) zero by cancellation is compared with an absolute floor
//! of 1e-12 times the largest magnitude of its row. Angles, curvature and unit normals are
//! compared to 1e-12 absolute (they are O(1)). Every test collects all mismatches over all
//! fixtures and fails listing them.

use meshcore::ops::{self, CsMat, MassKind, NormalWeighting};
use meshcore::spatial::FaceBvh;
use serde_json::Value;
use std::collections::BTreeMap;

struct Fixture {
    name: String,
    json: Value,
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
}

fn vec3s(v: &Value) -> Vec<[f64; 3]> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|p| {
            let a = p.as_array().expect("triple");
            [0, 1, 2].map(|k| a[k].as_f64().unwrap_or(f64::NAN))
        })
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    // null stands for a non-finite value (JSON has no NaN).
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

fn fixtures() -> Vec<Fixture> {
    let dir = meshlam_tests::fixture_dir("operators", "MESHLAM_OPERATORS_ORACLE_DIR");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no fixtures in {}", dir.display());
    paths
        .into_iter()
        .map(|p| {
            let json: Value =
                serde_json::from_str(&std::fs::read_to_string(&p).expect("read")).expect("json");
            let positions = vec3s(&json["positions"]);
            let faces = json["faces"]
                .as_array()
                .expect("faces")
                .iter()
                .map(|f| {
                    let a = f.as_array().expect("triple");
                    [0, 1, 2].map(|k| a[k].as_u64().expect("index") as u32)
                })
                .collect();
            Fixture {
                name: json["name"].as_str().expect("name").to_string(),
                json,
                positions,
                faces,
            }
        })
        .collect()
}

/// `|diff| <= tol`, false when either is NaN (so a NaN is always reported).
fn within(diff: f64, tol: f64) -> bool {
    diff.abs() <= tol
}

fn entries(m: &CsMat<f64>) -> BTreeMap<(usize, usize), f64> {
    let mut out = BTreeMap::new();
    for (i, row) in m.outer_iterator().enumerate() {
        for (j, &x) in row.iter() {
            *out.entry((i, j)).or_insert(0.0) += x;
        }
    }
    out
}

fn oracle_entries(v: &Value) -> BTreeMap<(usize, usize), f64> {
    let rows = v["rows"].as_array().expect("rows");
    let cols = v["cols"].as_array().expect("cols");
    let vals = floats(&v["vals"]);
    let mut out = BTreeMap::new();
    for k in 0..vals.len() {
        let key = (
            rows[k].as_u64().expect("row") as usize,
            cols[k].as_u64().expect("col") as usize,
        );
        *out.entry(key).or_insert(0.0) += vals[k];
    }
    out
}

/// Compares two sparse matrices entry by entry (missing = 0) with the tolerance of this file.
fn compare_matrix(
    name: &str,
    what: &str,
    ours: &CsMat<f64>,
    theirs: &Value,
    errors: &mut Vec<String>,
) {
    let a = entries(ours);
    let b = oracle_entries(theirs);
    let mut row_scale: BTreeMap<usize, f64> = BTreeMap::new();
    for (&(i, _), &x) in b.iter().chain(a.iter()) {
        let s = row_scale.entry(i).or_insert(0.0);
        *s = s.max(x.abs());
    }
    let keys: std::collections::BTreeSet<_> = a.keys().chain(b.keys()).copied().collect();
    for k in keys {
        let x = a.get(&k).copied().unwrap_or(0.0);
        let y = b.get(&k).copied().unwrap_or(0.0);
        let tol = 1e-12 * x.abs().max(y.abs()).max(row_scale[&k.0]);
        if !within(x - y, tol) {
            errors.push(format!("{name}: {what}{k:?}: ours {x:e}, libigl {y:e}"));
        }
    }
}

fn compare_rel(name: &str, what: &str, ours: &[f64], theirs: &[f64], errors: &mut Vec<String>) {
    if ours.len() != theirs.len() {
        errors.push(format!(
            "{name}: {what}: length {} vs {}",
            ours.len(),
            theirs.len()
        ));
        return;
    }
    for (i, (x, y)) in ours.iter().zip(theirs).enumerate() {
        if !(x == y || within(x - y, 1e-12 * x.abs().max(y.abs()))) {
            errors.push(format!("{name}: {what}[{i}]: ours {x:e}, libigl {y:e}"));
        }
    }
}

fn compare_abs(name: &str, what: &str, ours: &[f64], theirs: &[f64], errors: &mut Vec<String>) {
    if ours.len() != theirs.len() {
        errors.push(format!(
            "{name}: {what}: length {} vs {}",
            ours.len(),
            theirs.len()
        ));
        return;
    }
    for (i, (x, y)) in ours.iter().zip(theirs).enumerate() {
        if !within(x - y, 1e-12) {
            errors.push(format!("{name}: {what}[{i}]: ours {x:e}, libigl {y:e}"));
        }
    }
}

fn finish(errors: Vec<String>) {
    assert!(
        errors.is_empty(),
        "{} mismatches:\n{}",
        errors.len(),
        errors
            .iter()
            .take(40)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn cotan_laplacian_matches_libigl() {
    let mut errors = Vec::new();
    for f in fixtures() {
        let (l, report) = ops::cotan_laplacian(&f.positions, &f.faces).expect("cotan");
        assert!(
            report.degenerate_faces.is_empty() && report.clamped_entries == 0,
            "{}: {report:?}",
            f.name
        );
        compare_matrix(&f.name, "cotmatrix", &l, &f.json["cotmatrix"], &mut errors);
    }
    finish(errors);
}

#[test]
fn intrinsic_delaunay_laplacian_matches_libigl() {
    let mut errors = Vec::new();
    for f in fixtures() {
        if f.json["intrinsic_cotmatrix"].is_null() {
            continue;
        }
        let (l, _) =
            ops::intrinsic_delaunay_cotan_laplacian(&f.positions, &f.faces).expect("intrinsic");
        compare_matrix(
            &f.name,
            "intrinsic_cotmatrix",
            &l,
            &f.json["intrinsic_cotmatrix"],
            &mut errors,
        );
    }
    finish(errors);
}

#[test]
fn mass_matrices_match_libigl() {
    let mut errors = Vec::new();
    for f in fixtures() {
        for (kind, key) in [
            (MassKind::Barycentric, "mass_barycentric"),
            (MassKind::Voronoi, "mass_voronoi"),
        ] {
            let m = ops::mass::vertex_masses(&f.positions, &f.faces, kind).expect("mass");
            // libigl sizes the matrix by the largest face index + 1; ours has every vertex
            // (trailing unreferenced vertices get mass 0).
            let theirs = floats(&f.json[key]);
            let n = theirs.len().min(m.len());
            compare_rel(&f.name, key, &m[..n], &theirs, &mut errors);
            assert!(
                m[n..].iter().all(|&x| x == 0.0),
                "{}: trailing masses",
                f.name
            );
            // The matrix form carries the same diagonal.
            let mm = ops::mass_matrix(&f.positions, &f.faces, kind).expect("mass matrix");
            let diag: Vec<f64> = (0..m.len())
                .map(|i| mm.get(i, i).copied().unwrap_or(0.0))
                .collect();
            assert_eq!(diag, m);
        }
    }
    finish(errors);
}

#[test]
fn areas_angles_curvature_match_libigl() {
    let mut errors = Vec::new();
    for f in fixtures() {
        let a = ops::double_areas(&f.positions, &f.faces).expect("areas");
        compare_rel(
            &f.name,
            "doublearea",
            &a,
            &floats(&f.json["doublearea"]),
            &mut errors,
        );
        let ang: Vec<f64> = ops::internal_angles(&f.positions, &f.faces)
            .expect("angles")
            .concat();
        compare_abs(
            &f.name,
            "internal_angles",
            &ang,
            &vec3s(&f.json["internal_angles"]).concat(),
            &mut errors,
        );
        let k = ops::gaussian_curvature(&f.positions, &f.faces).expect("curvature");
        compare_abs(
            &f.name,
            "gaussian_curvature",
            &k,
            &floats(&f.json["gaussian_curvature"]),
            &mut errors,
        );
    }
    finish(errors);
}

#[test]
fn normals_match_libigl() {
    let mut errors = Vec::new();
    for f in fixtures() {
        let n = ops::face_normals(&f.positions, &f.faces)
            .expect("face normals")
            .concat();
        compare_abs(
            &f.name,
            "face_normals",
            &n,
            &vec3s(&f.json["face_normals"]).concat(),
            &mut errors,
        );
        for (w, key) in [
            (NormalWeighting::Uniform, "vertex_normals_uniform"),
            (NormalWeighting::Area, "vertex_normals_area"),
            (NormalWeighting::Angle, "vertex_normals_angle"),
        ] {
            let theirs = vec3s(&f.json[key]);
            let ours = ops::vertex_normals(&f.positions, &f.faces, w).expect("vertex normals");
            // libigl leaves NaN on an unreferenced vertex; ours is [0, 0, 0] there.
            let (o, t): (Vec<[f64; 3]>, Vec<[f64; 3]>) = ours
                .into_iter()
                .zip(theirs)
                .filter(|(_, t)| t.iter().all(|x| x.is_finite()))
                .unzip();
            compare_abs(&f.name, key, &o.concat(), &t.concat(), &mut errors);
        }
    }
    finish(errors);
}

#[test]
fn closest_points_match_libigl() {
    let mut errors = Vec::new();
    for f in fixtures() {
        let q = vec3s(&f.json["queries"]);
        let d = floats(&f.json["closest_sqr_distance"]);
        let fid: Vec<u32> = f.json["closest_face"]
            .as_array()
            .expect("faces")
            .iter()
            .map(|x| x.as_u64().expect("id") as u32)
            .collect();
        let bvh = FaceBvh::new(&f.positions, &f.faces).expect("bvh");
        let got = bvh.closest_points(&q).expect("closest");
        for (i, c) in got.iter().enumerate() {
            if !within(
                c.sqr_distance - d[i],
                1e-12 * d[i].abs().max(c.sqr_distance),
            ) {
                errors.push(format!(
                    "{}: query {i}: sqr distance ours {:e}, libigl {:e}",
                    f.name, c.sqr_distance, d[i]
                ));
            }
            if c.face != fid[i] {
                // Allowed only at an exact tie: libigl's face is as close as ours.
                let t = f.faces[fid[i] as usize].map(|v| f.positions[v as usize]);
                let (_, p) = meshcore::spatial::closest_point_on_triangle(q[i], &t);
                let dd: f64 = (0..3).map(|k| (p[k] - q[i][k]).powi(2)).sum();
                if !within(dd - c.sqr_distance, 1e-12 * dd.max(c.sqr_distance)) {
                    errors.push(format!(
                        "{}: query {i}: face ours {}, libigl {} (not a tie)",
                        f.name, c.face, fid[i]
                    ));
                }
            }
        }
    }
    finish(errors);
}
