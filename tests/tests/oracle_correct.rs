//! Oracle checks of `meshcore::remesh::correct_topology` against pymeshlab's midpoint
//! subdivision with the same edge threshold.
//!
//! `tests/oracles/correct_oracle.py` writes, for deformed grids with holes, icospheres and tori
//! (smooth and spiky fields) and the built-in head under the hair-like deformation,
//! `NAME.correct.json`: the input arrays (or, for the head, a digest of what the script built),
//! eps, pymeshlab's topology measures of the input, and what
//! `meshing_surface_subdivision_midpoint` iterated until no edge is longer than eps gives. The
//! committed fixtures are in `tests/fixtures/correct`; `MESHLAM_CORRECT_ORACLE_DIR` points these
//! tests at a fresh set (what `.ci/run` does).
//!
//! pymeshlab only splits (at midpoints, every too-long edge of an iteration at once), so it never
//! changes the topology and always splits at least what is needed: the correction must end with
//! no more vertices, the same topology (Euler characteristic, components, boundary loops, genus),
//! every edge at most eps (nothing is locked here) and a mesh passing `validate()`.

use meshcore::remesh::{correct_topology, Correction, CorrectionParams};
use meshcore::Mesh;
use meshlam_tests::fail_if_any;
use meshlam_tests::json::{count, float_string as float};
use serde_json::Value;
use std::sync::OnceLock;

/// One fixture and our correction of its input.
struct Case {
    name: String,
    json: Value,
    max_edge: f64,
    input: Mesh,
    /// `None` when the input could not be built or corrected (the reason is in `error`).
    output: Option<Correction>,
    error: Option<String>,
}

/// Integer micrometres (exact in both languages) to coordinates.
fn micro_positions(v: &Value) -> Vec<[f64; 3]> {
    v.as_array()
        .expect("a position list")
        .iter()
        .map(|p| {
            let p = p.as_array().expect("a position");
            [0, 1, 2].map(|k| p[k].as_i64().expect("an integer coordinate") as f64 / 1e6)
        })
        .collect()
}

fn faces_of(v: &Value) -> Vec<[u32; 3]> {
    v.as_array()
        .expect("faces")
        .iter()
        .map(|f| {
            let f = f.as_array().expect("a face");
            [0, 1, 2].map(|k| count(&f[k]) as u32)
        })
        .collect()
}

/// Deformed positions, rest positions and faces.
type Input = (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The built-in head under the hair-like deformation.
fn head_input() -> Input {
    let head = rig::procedural::builtin_head();
    let rest = head.template().to_vec();
    let faces = head.faces().to_vec();
    let scalp = head
        .region("scalp")
        .expect("the built-in head has a scalp region");
    let deformed = meshlam_tests::hair_like_deformation(&rest, &faces, scalp);
    (deformed, rest, faces)
}

fn edges_longer_than(positions: &[[f64; 3]], faces: &[[u32; 3]], eps: f64) -> (usize, f64) {
    let mesh = Mesh::from_triangles(positions.to_vec(), faces).expect("a valid mesh");
    let mut long = 0;
    let mut max = 0.0f64;
    for e in mesh.edges() {
        let l = mesh.edge_length(e);
        long += usize::from(l > eps);
        max = max.max(l);
    }
    (long, max)
}

fn load_case(json: Value) -> Case {
    let name = json["name"].as_str().expect("name").to_string();
    let max_edge = float(&json["max_edge"]);
    let (positions, reference, faces) = match json["kind"].as_str() {
        Some("arrays") => {
            let reference = match &json["reference_micro"] {
                Value::Null => None,
                r => Some(micro_positions(r)),
            };
            (
                micro_positions(&json["positions_micro"]),
                reference,
                faces_of(&json["faces"]),
            )
        }
        Some("builtin_head_hair") => {
            let (deformed, rest, faces) = head_input();
            (deformed, Some(rest), faces)
        }
        other => panic!("{name}: unknown fixture kind {other:?}"),
    };
    let input = Mesh::from_triangles(positions, &faces)
        .unwrap_or_else(|e| panic!("{name}: the input is not a valid mesh: {e}"));
    let mut params = CorrectionParams::new(max_edge);
    params.reference = reference;
    let (output, error) = match correct_topology(&input, &params) {
        Ok(c) => (Some(c), None),
        Err(e) => (None, Some(format!("correct_topology failed: {e}"))),
    };
    Case {
        name,
        json,
        max_edge,
        input,
        output,
        error,
    }
}

/// Every fixture, corrected once (the head takes a moment) and shared by the tests.
fn cases() -> &'static [Case] {
    static CASES: OnceLock<Vec<Case>> = OnceLock::new();
    CASES.get_or_init(|| {
        let dir = meshlam_tests::fixture_dir("correct", "MESHLAM_CORRECT_ORACLE_DIR");
        let files = meshlam_tests::files_with_suffix(&dir, ".correct.json")
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            !files.is_empty(),
            "no *.correct.json fixtures in {}",
            dir.display()
        );
        files
            .into_iter()
            .map(|path| {
                let text = std::fs::read_to_string(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                let json: Value = serde_json::from_str(&text)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                load_case(json)
            })
            .collect()
    })
}

/// The corrected meshes of the cases that ran; a case that failed to run is a problem itself.
fn outputs(problems: &mut Vec<String>) -> Vec<(&'static Case, &'static Correction)> {
    let mut out = Vec::new();
    for c in cases() {
        match (&c.output, &c.error) {
            (Some(o), _) => out.push((c, o)),
            (None, e) => problems.push(format!("{}: {}", c.name, e.as_deref().unwrap_or("?"))),
        }
    }
    out
}

/// Euler characteristic, components, boundary loops and genus of a mesh (orientable, every
/// component with `chi_i = 2 - 2 g_i - b_i`, so `g = (2 C - chi - B) / 2`).
fn topology(m: &Mesh) -> [i64; 4] {
    let chi = m.euler_characteristic();
    let comps = m.connected_components().count as i64;
    let loops = m.boundary_loops().len() as i64;
    [chi, comps, loops, (2 * comps - chi - loops) / 2]
}

/// pymeshlab's measures in the same order (`get_topological_measures`).
fn oracle_topology(v: &Value, euler: &Value) -> [i64; 4] {
    let n = |k: &str| {
        v[k].as_i64()
            .unwrap_or_else(|| panic!("measure {k} missing in {v}"))
    };
    [
        euler.as_i64().expect("euler_characteristic"),
        n("connected_components_number"),
        n("number_holes"),
        n("genus"),
    ]
}

/// The corpus exercises folds, edges stretched 10x and more, open and
/// closed meshes, genus 1, a case without a reference, and the hair-like head.
#[test]
fn corpus_covers_folds_stretches_and_topologies() {
    let cs = cases();
    let input = |c: &Case, k: &str| c.json["input"][k].clone();
    assert!(
        cs.iter()
            .any(|c| input(c, "folded_faces").as_u64().unwrap_or(0) >= 10),
        "no case folds 10 faces or more"
    );
    assert!(
        cs.iter()
            .any(|c| input(c, "max_stretch").as_f64().unwrap_or(0.0) >= 10.0),
        "no case stretches an edge 10x"
    );
    assert!(
        cs.iter()
            .any(|c| c.json["reference_micro"].is_null() && c.json["kind"] == "arrays"),
        "no case without a reference"
    );
    let tops: Vec<[i64; 4]> = cs.iter().map(|c| topology(&c.input)).collect();
    assert!(
        tops.iter().any(|t| t[2] >= 2),
        "no input with several holes"
    );
    assert!(
        tops.iter().any(|t| t[2] == 0 && t[3] == 0),
        "no closed sphere"
    );
    assert!(tops.iter().any(|t| t[3] == 1), "no genus-1 input");
    assert!(
        cs.iter().any(|c| c.json["kind"] == "builtin_head_hair"),
        "no head"
    );
    for c in cs {
        assert!(
            input(c, "long_edges").as_u64().unwrap() > 0,
            "{}: nothing to split",
            c.name
        );
    }
}

/// Our inputs are pymeshlab's: same counts and topology measures, and the head rebuilt here
/// from `rig::procedural::builtin_head()` matches the digest of the script's head.
#[test]
fn inputs_match_the_oracle_inputs() {
    let mut problems = Vec::new();
    for c in cases() {
        let i = &c.json["input"];
        let ours = topology(&c.input);
        let theirs = oracle_topology(&i["measures"], &i["euler_characteristic"]);
        if ours != theirs {
            problems.push(format!(
                "{}: input topology [chi, components, loops, genus] ours {ours:?}, pymeshlab {theirs:?}",
                c.name
            ));
        }
        if c.input.n_vertices() != count(&i["vertices"]) || c.input.n_faces() != count(&i["faces"])
        {
            problems.push(format!("{}: input counts differ", c.name));
        }
        let (positions, faces) = c.input.to_triangles();
        let (long, max) = edges_longer_than(&positions, &faces, c.max_edge);
        if long != count(&i["long_edges"]) || (max - float(&i["max_edge"])).abs() > 1e-12 * max {
            problems.push(format!(
                "{}: {long} edges > eps (longest {max}), the script measured {} (longest {})",
                c.name, i["long_edges"], i["max_edge"]
            ));
        }
        if c.json["kind"] == "builtin_head_hair" {
            let h = &c.json["head"];
            let (deformed, rest, faces) = head_input();
            let scalp = rig::procedural::builtin_head().region("scalp").unwrap();
            let sum: f64 = deformed.iter().flatten().sum();
            let moved: f64 = deformed
                .iter()
                .zip(&rest)
                .map(|(p, q)| {
                    let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
                })
                .sum();
            let (before, _) = edges_longer_than(&rest, &faces, c.max_edge);
            let ints = [
                ("vertices", deformed.len()),
                ("faces", faces.len()),
                ("scalp_vertices", scalp.len()),
                ("long_edges", long),
                ("long_edges_before", before),
            ];
            for (k, ours) in ints {
                if ours != count(&h[k]) {
                    problems.push(format!("head: {k}: ours {ours}, script {}", h[k]));
                }
            }
            for (k, ours) in [
                ("position_sum", sum),
                ("displacement_sum", moved),
                ("max_edge", max),
            ] {
                let theirs = float(&h[k]);
                if (ours - theirs).abs() > 1e-9 * theirs.abs().max(1.0) {
                    problems.push(format!("head: {k}: ours {ours}, script {theirs}"));
                }
            }
        }
        // The oracle itself: midpoint subdivision keeps the topology.
        let p = &c.json["pymeshlab"];
        let after = oracle_topology(&p["measures"], &p["euler_characteristic"]);
        if after != theirs {
            problems.push(format!(
                "{}: pymeshlab's subdivision changed the topology {theirs:?} -> {after:?}",
                c.name
            ));
        }
    }
    fail_if_any(
        "inputs against the oracle's (after a change to the built-in head, rerun \
         tests/oracles/correct_oracle.py to regenerate tests/fixtures/correct)",
        problems,
    );
}

/// No more output vertices than pymeshlab's midpoint subdivision with the same threshold.
#[test]
fn no_more_vertices_than_pymeshlab_midpoint() {
    let mut problems = Vec::new();
    for (c, out) in outputs(&mut problems) {
        let theirs = count(&c.json["pymeshlab"]["vertices"]);
        if out.mesh.n_vertices() > theirs {
            problems.push(format!(
                "{}: {} output vertices, pymeshlab's midpoint subdivision ends with {theirs} ({} in)",
                c.name,
                out.mesh.n_vertices(),
                c.input.n_vertices()
            ));
        }
    }
    fail_if_any("vertex counts against pymeshlab", problems);
}

/// The same Euler characteristic, components, boundary loops and genus as the input (and as
/// pymeshlab's split-only output).
#[test]
fn topology_is_kept() {
    let mut problems = Vec::new();
    for (c, out) in outputs(&mut problems) {
        let p = &c.json["pymeshlab"];
        let theirs = oracle_topology(&p["measures"], &p["euler_characteristic"]);
        let ours = topology(&out.mesh);
        if ours != theirs {
            problems.push(format!(
                "{}: [chi, components, boundary loops, genus] ours {ours:?}, pymeshlab {theirs:?}",
                c.name
            ));
        }
    }
    fail_if_any("topology against pymeshlab", problems);
}

/// Every output edge is at most eps (nothing is locked, so nothing may be pinned), the report
/// says so, and the mesh passes `validate()` with the provenance shaped like the mesh.
#[test]
fn edges_are_short_and_the_mesh_valid() {
    let mut problems = Vec::new();
    for (c, out) in outputs(&mut problems) {
        if let Err(e) = out.mesh.validate() {
            problems.push(format!("{}: validate(): {e}", c.name));
            continue;
        }
        let longest = out
            .mesh
            .edges()
            .map(|e| out.mesh.edge_length(e))
            .fold(0.0f64, f64::max);
        if longest > c.max_edge {
            problems.push(format!(
                "{}: longest edge {longest} > eps {}",
                c.name, c.max_edge
            ));
        }
        let r = &out.report;
        if r.max_unlocked_edge_out > c.max_edge || r.pinned_long_edges != 0 {
            problems.push(format!(
                "{}: report: max unlocked edge {}, {} pinned long edges",
                c.name, r.max_unlocked_edge_out, r.pinned_long_edges
            ));
        }
        if (r.max_edge_out - longest).abs() > 0.0 {
            problems.push(format!(
                "{}: report max_edge_out {} but the longest edge is {longest}",
                c.name, r.max_edge_out
            ));
        }
        if out.provenance.rows() != out.mesh.n_vertices()
            || out.provenance.cols() != c.input.n_vertices()
        {
            problems.push(format!(
                "{}: P is {:?}, expected {} x {}",
                c.name,
                out.provenance.shape(),
                out.mesh.n_vertices(),
                c.input.n_vertices()
            ));
        }
    }
    fail_if_any("output edges and validity", problems);
}
