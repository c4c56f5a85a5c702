//! Oracle checks of `meshcore::import` on the topology corpus.
//!
//! `tests/oracles/topology_oracle.py` writes, for every generated mesh, `NAME.obj` and
//! `NAME.oracle.json`: the raw arrays, the values by definition (cross-checked
//! against libigl, OpenMesh, pymeshlab and trimesh, see the script), what OpenMesh's `add_face`
//! refused, and libigl's reference orientation fix (`bfs_orient` + `orient_outward`) with the
//! pymeshlab measures of the reference repair. The committed fixtures are in
//! `tests/fixtures/topology`; `MESHLAM_ORACLE_DIR` points these tests at a fresh set (what
//! `.ci/run` does).
//!
//! Every test collects all mismatches over all fixtures and fails listing them.

use meshcore::import::{import_repair, inspect, read_obj, DefectReport, ImportOptions, Repaired};
use meshcore::FaceId;
use meshlam_tests::fail_if_any;
use meshlam_tests::json::{count as usize_of, float_string as number, u32_list};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// One fixture: its name, parsed JSON and raw arrays.
struct Fixture {
    name: String,
    obj: PathBuf,
    json: Value,
    positions: Vec<[f64; 3]>,
    faces: Vec<[i64; 3]>,
}

impl Fixture {
    fn expected(&self, key: &str) -> &Value {
        &self.json["expected"][key]
    }

    fn options(&self) -> ImportOptions {
        ImportOptions {
            area_tolerance: meshcore::degeneracy::AreaTolerance::Absolute(
                self.json["zero_area_tolerance"]
                    .as_f64()
                    .expect("zero_area_tolerance"),
            ),
        }
    }
}

fn pair_list(v: &Value) -> Vec<[u32; 2]> {
    v.as_array()
        .unwrap_or_else(|| panic!("expected a list, got {v}"))
        .iter()
        .map(|p| {
            let p = u32_list(p);
            [p[0], p[1]]
        })
        .collect()
}

fn load_fixtures() -> Vec<Fixture> {
    let dir = meshlam_tests::fixture_dir("topology", "MESHLAM_ORACLE_DIR");
    let files =
        meshlam_tests::files_with_suffix(&dir, ".oracle.json").unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !files.is_empty(),
        "no *.oracle.json fixtures in {}",
        dir.display()
    );
    files
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let json: Value =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let name = json["name"].as_str().expect("name").to_string();
            let positions = json["positions"]
                .as_array()
                .expect("positions")
                .iter()
                .map(|p| {
                    let p = p.as_array().expect("a position");
                    [number(&p[0]), number(&p[1]), number(&p[2])]
                })
                .collect();
            let faces = json["faces"]
                .as_array()
                .expect("faces")
                .iter()
                .map(|f| {
                    let f = f.as_array().expect("a face");
                    [0, 1, 2].map(|k| f[k].as_i64().expect("an index"))
                })
                .collect();
            Fixture {
                obj: dir.join(format!("{name}.obj")),
                name,
                json,
                positions,
                faces,
            }
        })
        .collect()
}

/// Compares one value and records a mismatch naming the fixture and key.
fn same<T: PartialEq + std::fmt::Debug>(
    problems: &mut Vec<String>,
    fx: &Fixture,
    key: &str,
    ours: T,
    oracle: T,
) {
    if ours != oracle {
        problems.push(format!(
            "{}: {key}: ours {ours:?}, oracle {oracle:?}",
            fx.name
        ));
    }
}

fn report_of(fx: &Fixture) -> DefectReport {
    inspect(&fx.positions, &fx.faces, &fx.options())
        .unwrap_or_else(|e| panic!("{}: inspect failed: {e}", fx.name))
}

#[test]
fn corpus_covers_every_defect_class() {
    let fixtures = load_fixtures();
    let classes: BTreeSet<String> = fixtures
        .iter()
        .flat_map(|f| {
            f.json["defects"]
                .as_array()
                .expect("defects")
                .iter()
                .map(|d| d.as_str().unwrap().to_string())
        })
        .collect();
    for class in [
        "out_of_range_index",
        "negative_index",
        "nonfinite_coordinate",
        "repeated_vertex",
        "zero_area",
        "zero_area_relative",
        "zero_area_absolute",
        "duplicate_face",
        "non_manifold_edge",
        "non_manifold_vertex",
        "orientation",
        "non_orientable",
        "unreferenced_vertex",
        "orientation_inward",
    ] {
        assert!(
            classes.contains(class),
            "no fixture for the defect class {class}"
        );
    }
    assert!(
        fixtures
            .iter()
            .any(|f| f.json["defects"].as_array().unwrap().is_empty()),
        "no clean fixture"
    );
}

#[test]
fn obj_reader_gives_the_raw_arrays() {
    let mut problems = Vec::new();
    for fx in load_fixtures() {
        let data = match read_obj(&fx.obj) {
            Ok(d) => d,
            Err(e) => {
                problems.push(format!("{}: read_obj failed: {e}", fx.name));
                continue;
            }
        };
        let same_bits = data.positions.len() == fx.positions.len()
            && data.positions.iter().zip(&fx.positions).all(|(a, b)| {
                a.iter()
                    .zip(b)
                    .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
            });
        if !same_bits {
            problems.push(format!(
                "{}: positions read from the OBJ differ from the oracle's arrays",
                fx.name
            ));
        }
        same(
            &mut problems,
            &fx,
            "faces",
            data.faces.clone(),
            fx.faces.clone(),
        );
    }
    fail_if_any("OBJ reader", problems);
}

#[test]
fn inspect_matches_the_oracles() {
    let mut problems = Vec::new();
    for fx in load_fixtures() {
        let r = report_of(&fx);
        let p = &mut problems;
        same(
            p,
            &fx,
            "vertices",
            r.vertices,
            usize_of(fx.expected("vertices")),
        );
        same(p, &fx, "faces", r.faces, usize_of(fx.expected("faces")));
        same(p, &fx, "edges", r.edges, usize_of(fx.expected("edges")));
        same(
            p,
            &fx,
            "boundary_edges",
            r.boundary_edges,
            usize_of(fx.expected("boundary_edges")),
        );
        same(
            p,
            &fx,
            "components",
            r.components,
            usize_of(fx.expected("components")),
        );
        same(
            p,
            &fx,
            "boundary_loops",
            r.boundary_loops,
            usize_of(fx.expected("boundary_loops")),
        );
        let euler = fx.expected("euler_characteristic").as_i64().expect("euler");
        same(
            p,
            &fx,
            "euler_characteristic",
            r.euler_characteristic,
            euler,
        );
        let oor: Vec<[i64; 2]> = r
            .out_of_range_indices
            .iter()
            .map(|d| [i64::from(d.face), i64::from(d.corner)])
            .collect();
        let want_oor: Vec<[i64; 2]> = pair_list(fx.expected("out_of_range_indices"))
            .iter()
            .map(|x| x.map(i64::from))
            .collect();
        same(p, &fx, "out_of_range_indices", oor, want_oor);
        for d in &r.out_of_range_indices {
            let raw = fx.faces[d.face as usize][d.corner as usize];
            same(p, &fx, "out_of_range value", d.value, raw);
        }
        same(
            p,
            &fx,
            "nonfinite_vertices",
            r.nonfinite_vertices.clone(),
            u32_list(fx.expected("nonfinite_vertices")),
        );
        let repeated: Vec<u32> = r.repeated_vertex_faces.iter().map(|d| d.face).collect();
        same(
            p,
            &fx,
            "repeated_vertex_faces",
            repeated,
            u32_list(fx.expected("repeated_vertex_faces")),
        );
        let zero: Vec<u32> = r.degenerate_faces.iter().map(|d| d.face).collect();
        same(
            p,
            &fx,
            "zero_area_faces",
            zero,
            u32_list(fx.expected("zero_area_faces")),
        );
        // The default, scale-free test against the oracle's relative definition.
        let flat: Vec<u32> = inspect(&fx.positions, &fx.faces, &ImportOptions::default())
            .unwrap_or_else(|e| panic!("{}: inspect failed: {e}", fx.name))
            .degenerate_faces
            .iter()
            .map(|d| d.face)
            .collect();
        same(
            p,
            &fx,
            "flat_faces",
            flat,
            u32_list(fx.expected("flat_faces")),
        );
        // The oracle lists the later members of each duplicate group (pymeshlab keeps the first).
        let mut later: Vec<u32> = r
            .duplicate_faces
            .iter()
            .flat_map(|g| g[1..].iter().copied())
            .collect();
        later.sort_unstable();
        same(
            p,
            &fx,
            "duplicate_faces",
            later,
            u32_list(fx.expected("duplicate_faces")),
        );
        let nme: Vec<[u32; 2]> = r.non_manifold_edges.iter().map(|e| e.vertices).collect();
        same(
            p,
            &fx,
            "non_manifold_edges",
            nme,
            pair_list(fx.expected("non_manifold_edges")),
        );
        let nme_faces: Vec<usize> = r.non_manifold_edges.iter().map(|e| e.faces.len()).collect();
        let want_counts = u32_list(fx.expected("non_manifold_edge_face_counts"))
            .iter()
            .map(|&c| c as usize)
            .collect();
        same(
            p,
            &fx,
            "non_manifold_edge_face_counts",
            nme_faces,
            want_counts,
        );
        let nmv: Vec<u32> = r.non_manifold_vertices.iter().map(|v| v.vertex).collect();
        same(
            p,
            &fx,
            "non_manifold_vertices",
            nmv,
            u32_list(fx.expected("non_manifold_vertices")),
        );
        let mut conflicts: Vec<[u32; 2]> = r
            .orientation_conflicts
            .iter()
            .map(|c| {
                [
                    c.vertices[0].min(c.vertices[1]),
                    c.vertices[0].max(c.vertices[1]),
                ]
            })
            .collect();
        conflicts.sort_unstable();
        same(
            p,
            &fx,
            "orientation_conflicts",
            conflicts,
            pair_list(fx.expected("orientation_conflicts")),
        );
        same(
            p,
            &fx,
            "unreferenced_vertices",
            r.unreferenced_vertices.clone(),
            u32_list(fx.expected("unreferenced_vertices")),
        );
        // An inward-facing closed surface is consistently oriented: not an inspect defect; nor
        // is a face only the default, relative test calls flat (this test is absolute).
        let clean = clean_for(&fx, "zero_area_relative");
        same(p, &fx, "is_clean", r.is_clean(), clean);
    }
    fail_if_any("inspect against the oracles", problems);
}

/// Whether the fixture is meant to be clean for an inspect that does not see `unseen` (the kind
/// of zero-area face the other tolerance finds): inward closed surfaces are no inspect defect.
fn clean_for(fx: &Fixture, unseen: &str) -> bool {
    fx.json["defects"]
        .as_array()
        .unwrap()
        .iter()
        .all(|d| d == "orientation_inward" || d == unseen)
}

/// `meshlam inspect --json` on the fixture's OBJ file: the counts of its keys and the
/// indices under `details`. (The CLI uses the default, relative degeneracy test: its
/// `degenerate_faces` are the oracle's `flat_faces`.)
#[test]
fn inspect_json_matches_the_oracles() {
    let mut problems = Vec::new();
    for fx in load_fixtures() {
        let v = match netbridge::pipeline::inspect_file(&fx.obj).map(serde_json::to_value) {
            Ok(Ok(v)) => v,
            Ok(Err(e)) => {
                problems.push(format!("{}: inspect --json failed: {e}", fx.name));
                continue;
            }
            Err(e) => {
                problems.push(format!("{}: inspect --json failed: {e}", fx.name));
                continue;
            }
        };
        let p = &mut problems;
        let count = |key: &str| v[key].as_u64().map(|n| n as usize);
        let listed = |key: &str| fx.expected(key).as_array().map(Vec::len);
        for key in [
            "vertices",
            "faces",
            "edges",
            "boundary_edges",
            "components",
            "boundary_loops",
        ] {
            same(
                p,
                &fx,
                key,
                count(key),
                fx.expected(key).as_u64().map(|n| n as usize),
            );
        }
        same(
            p,
            &fx,
            "euler_characteristic",
            v["euler_characteristic"].as_i64(),
            fx.expected("euler_characteristic").as_i64(),
        );
        for key in [
            "non_manifold_edges",
            "non_manifold_vertices",
            "duplicate_faces",
            "orientation_conflicts",
            "unreferenced_vertices",
            "nonfinite_vertices",
            "out_of_range_indices",
            "repeated_vertex_faces",
        ] {
            same(p, &fx, key, count(key), listed(key));
        }
        // Faces repeating a vertex have their own key, so `degenerate_faces` counts the flat
        // faces of the default test.
        same(
            p,
            &fx,
            "degenerate_faces",
            count("degenerate_faces"),
            listed("flat_faces"),
        );
        let d = &v["details"];
        for key in ["nonfinite_vertices", "unreferenced_vertices"] {
            let ours: Option<Vec<u32>> = d[key].as_array().map(|_| u32_list(&d[key]));
            same(
                p,
                &fx,
                &format!("details.{key}"),
                ours,
                Some(u32_list(fx.expected(key))),
            );
        }
        let edges_of = |key: &str, field: &str| -> Option<Vec<[u32; 2]>> {
            let mut out: Vec<[u32; 2]> = d[key]
                .as_array()?
                .iter()
                .map(|x| {
                    let e = u32_list(&x[field]);
                    [e[0].min(e[1]), e[0].max(e[1])]
                })
                .collect();
            out.sort_unstable();
            Some(out)
        };
        same(
            p,
            &fx,
            "details.non_manifold_edges",
            edges_of("non_manifold_edges", "vertices"),
            Some(pair_list(fx.expected("non_manifold_edges"))),
        );
        same(
            p,
            &fx,
            "details.orientation_conflicts",
            edges_of("orientation_conflicts", "edge"),
            Some(pair_list(fx.expected("orientation_conflicts"))),
        );
        let clean = clean_for(&fx, "zero_area_absolute");
        same(p, &fx, "clean", v["clean"].as_bool(), Some(clean));
    }
    fail_if_any("inspect --json against the oracles", problems);
}

/// What OpenMesh's `add_face` refuses (a third face on an edge, a duplicate, a face wound
/// against its neighbour) must be in our report, and each of our edge defects must make
/// OpenMesh refuse something.
#[test]
fn openmesh_refusals_are_reported() {
    let mut problems = Vec::new();
    for fx in load_fixtures() {
        let r = report_of(&fx);
        let refused = u32_list(&fx.json["oracles"]["openmesh"]["refused_faces"]);
        let mut flagged: BTreeSet<u32> = BTreeSet::new();
        flagged.extend(r.duplicate_faces.iter().flat_map(|g| g.iter().copied()));
        flagged.extend(
            r.non_manifold_edges
                .iter()
                .flat_map(|e| e.faces.iter().copied()),
        );
        flagged.extend(r.orientation_conflicts.iter().flat_map(|c| c.faces));
        for f in &refused {
            if !flagged.contains(f) {
                problems.push(format!(
                    "{}: OpenMesh refused face {f}, our report does not flag it",
                    fx.name
                ));
            }
        }
        let edge_defects = !r.non_manifold_edges.is_empty() || !r.orientation_conflicts.is_empty();
        if edge_defects && refused.is_empty() {
            problems.push(format!(
                "{}: we report edge defects, OpenMesh accepted every face",
                fx.name
            ));
        }
    }
    fail_if_any("OpenMesh add_face", problems);
}

fn repair(fx: &Fixture) -> Repaired {
    import_repair(&fx.positions, &fx.faces, &fx.options())
        .unwrap_or_else(|e| panic!("{}: repair failed: {e}", fx.name))
}

/// Whether output face `f` of `r` is wound against its input face (None: it is not a
/// permutation of the input face, which is a mismatch in itself).
fn flipped_in_output(fx: &Fixture, r: &Repaired, f: usize) -> Option<bool> {
    let input = fx.faces[r.face_map[f] as usize];
    let out = r
        .mesh
        .face_vertices(FaceId(f as u32))
        .map(|v| i64::from(r.vertex_map[v.index()]));
    let rotations = [[0, 1, 2], [1, 2, 0], [2, 0, 1]];
    let forward = rotations.iter().any(|k| k.map(|i| out[i]) == input);
    let backward = rotations
        .iter()
        .any(|k| k.map(|i| out[i]) == [input[0], input[2], input[1]]);
    match (forward, backward) {
        (true, false) => Some(false),
        (false, true) => Some(true),
        _ => None,
    }
}

/// Repair keeps the faces the reference keeps and orients them like libigl: the same winding
/// for every face of a closed orientable component (`orient_outward`), one consistent choice
/// per open component (`bfs_orient` is defined up to a flip there).
#[test]
fn repair_orients_like_libigl() {
    let mut problems = Vec::new();
    for fx in load_fixtures() {
        let r = repair(&fx);
        let o = &fx.json["orientation"];
        let kept = u32_list(&o["kept_faces"]);
        let mut ours_kept = r.face_map.clone();
        ours_kept.sort_unstable();
        same(&mut problems, &fx, "kept faces", ours_kept, kept.clone());
        let mut ours: BTreeMap<u32, bool> = BTreeMap::new();
        for f in 0..r.mesh.n_faces() {
            match flipped_in_output(&fx, &r, f) {
                Some(flip) => {
                    ours.insert(r.face_map[f], flip);
                }
                None => problems.push(format!(
                    "{}: output face {f} is not its input face {}",
                    fx.name, r.face_map[f]
                )),
            }
        }
        let component = u32_list(&o["component"]);
        let compare: Vec<&str> = o["component_compare"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        let reference: Vec<Option<bool>> = o["flipped"]
            .as_array()
            .unwrap()
            .iter()
            .map(Value::as_bool)
            .collect();
        // Per component: does our winding equal libigl's on every face / on none?
        let mut agree: BTreeMap<u32, BTreeSet<bool>> = BTreeMap::new();
        for ((&f, &c), want) in kept.iter().zip(&component).zip(&reference) {
            let (Some(&mine), Some(want)) = (ours.get(&f), want) else {
                continue;
            };
            agree.entry(c).or_default().insert(mine == *want);
        }
        for (c, values) in agree {
            match compare[c as usize] {
                "exact" if values != BTreeSet::from([true]) => problems.push(format!(
                    "{}: closed component {c}: some faces are wound unlike libigl orient_outward",
                    fx.name
                )),
                "up_to_flip" if values.len() != 1 => problems.push(format!(
                    "{}: open component {c}: winding is not libigl's bfs_orient up to one flip",
                    fx.name
                )),
                _ => {}
            }
        }
    }
    fail_if_any("repair orientation against libigl", problems);
}

/// The repaired mesh is a valid two-manifold with no defect left, and has the counts pymeshlab
/// measured on the reference repair (face count always; the other measures when the reference
/// needed no vertex split, since split strategies may legitimately differ).
#[test]
fn repaired_meshes_are_two_manifold() {
    let mut problems = Vec::new();
    for fx in load_fixtures() {
        let r = repair(&fx);
        if let Err(e) = r.mesh.validate() {
            problems.push(format!("{}: repaired mesh fails validate(): {e}", fx.name));
            continue;
        }
        let positions = r.mesh.positions().to_vec();
        let faces: Vec<[u32; 3]> = r
            .mesh
            .faces()
            .map(|f| r.mesh.face_vertices(f).map(|v| v.0))
            .collect();
        let after =
            inspect(&positions, &faces, &fx.options()).expect("inspect of the repaired mesh");
        if !after.is_clean() {
            problems.push(format!(
                "{}: repaired mesh still has defects: {after}",
                fx.name
            ));
        }
        let rep = &fx.json["repair"];
        same(
            &mut problems,
            &fx,
            "repaired faces",
            r.mesh.n_faces(),
            usize_of(&rep["faces"]),
        );
        let Some(m) = rep.get("measures") else {
            continue;
        };
        same(
            &mut problems,
            &fx,
            "pymeshlab is_mesh_two_manifold",
            true,
            m["is_mesh_two_manifold"].as_bool().unwrap(),
        );
        let no_split = fx.json["orientation"]["component_compare"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c != "none");
        if no_split {
            same(
                &mut problems,
                &fx,
                "repaired vertices",
                after.vertices,
                usize_of(&m["vertices_number"]),
            );
            same(
                &mut problems,
                &fx,
                "repaired edges",
                after.edges,
                usize_of(&m["edges_number"]),
            );
            same(
                &mut problems,
                &fx,
                "repaired boundary edges",
                after.boundary_edges,
                usize_of(&m["boundary_edges"]),
            );
            same(
                &mut problems,
                &fx,
                "repaired components",
                after.components,
                usize_of(&m["connected_components_number"]),
            );
            same(
                &mut problems,
                &fx,
                "repaired holes",
                after.boundary_loops,
                usize_of(&m["number_holes"]),
            );
        }
    }
    fail_if_any("repaired meshes", problems);
}
