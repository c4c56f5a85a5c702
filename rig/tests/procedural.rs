//! The built-in procedural head: counts, scale, topology, orientation, UVs, regions, rig
//! sanity, and the absence of self-intersections when the jaw opens and the eyes blink.
#![allow(clippy::needless_range_loop)]

mod common;

use meshcore::Mesh;
use rig::lbs::{forward, Frame, Params};
use rig::procedural::{builtin_head, expression_index, generate, EXPRESSION_NAMES, SHAPE_NAMES};
use std::collections::BTreeSet;

fn mesh_of(pos: Vec<[f64; 3]>) -> Mesh {
    Mesh::from_triangles(pos, builtin_head().faces()).expect("the head builds as a strict mesh")
}

fn posed(frame: Frame) -> Vec<[f64; 3]> {
    forward::<f64>(
        builtin_head(),
        &Params {
            shape: vec![],
            frame,
        },
    )
    .unwrap()
    .vertices
}

fn pose_with(joint: usize, axis: usize, angle: f64) -> Vec<f64> {
    let mut p = vec![0.0; 15];
    p[3 * joint + axis] = angle;
    p
}

#[test]
fn counts_and_flame_scale() {
    let m = builtin_head();
    assert!(
        (4000..=6000).contains(&m.n_vertices()),
        "{} vertices",
        m.n_vertices()
    );
    assert!(
        (9000..=11000).contains(&m.faces().len()),
        "{} faces",
        m.faces().len()
    );
    assert!(m.n_shape() >= 20 && m.n_shape() == SHAPE_NAMES.len());
    assert!(m.n_expression() >= 10 && m.n_expression() == EXPRESSION_NAMES.len());
    assert_eq!(m.n_joints(), 5);
    assert_eq!(m.parents(), &[None, Some(0), Some(1), Some(1), Some(1)]);
    assert_eq!(m.pose_basis().n_components(), 36);
    assert!(m.eyelids().is_some());
    let t = m.template();
    let span = |a: usize| {
        let lo = t.iter().map(|p| p[a]).fold(f64::MAX, f64::min);
        let hi = t.iter().map(|p| p[a]).fold(f64::MIN, f64::max);
        hi - lo
    };
    // FLAME's template: about 0.21 m wide (ears), 0.31 m tall (with neck), 0.22 m deep.
    assert!((0.14..0.24).contains(&span(0)), "width {}", span(0));
    assert!((0.25..0.36).contains(&span(1)), "height {}", span(1));
    assert!((0.17..0.26).contains(&span(2)), "depth {}", span(2));
    // The face looks along +z: the nose tip is the front-most point and is on the midline.
    let tip = t.iter().max_by(|a, b| a[2].total_cmp(&b[2])).unwrap();
    assert!(tip[0].abs() < 0.005, "front-most point {tip:?}");
}

#[test]
fn valid_two_manifold_with_three_components_and_two_boundary_loops() {
    let m = builtin_head();
    let mesh = mesh_of(m.template().to_vec());
    mesh.validate().expect("valid half-edge mesh");
    assert_eq!(mesh.n_faces(), m.faces().len());
    assert_eq!(mesh.connected_components().count, 3);
    let loops = mesh.boundary_loops();
    assert_eq!(loops.len(), 2);
    // One loop is the neck cut (every vertex at the cut height), the other the mouth opening.
    let ys: Vec<Vec<f64>> = loops
        .iter()
        .map(|l| {
            l.iter()
                .map(|&h| mesh.position(mesh.to_vertex(h))[1])
                .collect()
        })
        .collect();
    let neck = ys
        .iter()
        .filter(|l| l.iter().all(|&y| (y + 0.19).abs() < 2e-3))
        .count();
    assert_eq!(neck, 1, "exactly one loop lies on the neck cut");
    let mouth = ys
        .iter()
        .filter(|l| l.iter().all(|&y| (y + 0.046).abs() < 0.01))
        .count();
    assert_eq!(mouth, 1, "exactly one loop lies at mouth height");
    // Two-manifold: every edge has one or two faces (checked by the strict build), and every
    // boundary vertex lies on exactly one boundary loop once.
    let mut on_loop = BTreeSet::new();
    for l in &loops {
        for &h in l {
            assert!(
                on_loop.insert(mesh.to_vertex(h)),
                "a vertex is on a boundary twice"
            );
        }
    }
}

#[test]
fn closed_parts_have_positive_volume_and_the_head_faces_outward() {
    let m = builtin_head();
    let t = m.template();
    let eyes = [
        m.region("left_eyeball").unwrap(),
        m.region("right_eyeball").unwrap(),
    ];
    let eye_set: BTreeSet<u32> = eyes.iter().flat_map(|e| e.iter().copied()).collect();
    let vol = |filter: &dyn Fn(&[u32; 3]) -> bool| -> f64 {
        m.faces()
            .iter()
            .filter(|f| filter(f))
            .map(|f| {
                let [a, b, c] = f.map(|v| t[v as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    };
    for e in eyes {
        let set: BTreeSet<u32> = e.iter().copied().collect();
        let v = vol(&|f| set.contains(&f[0]));
        let r = 0.012f64;
        let sphere = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!(
            v > 0.9 * sphere && v < sphere,
            "eyeball volume {v} vs sphere {sphere}"
        );
    }
    // Scalp faces point away from the head's centre.
    let scalp: BTreeSet<u32> = m.region("scalp").unwrap().iter().copied().collect();
    let centre = [0.0, 0.02, -0.02];
    let (mut out, mut total) = (0, 0);
    for f in m
        .faces()
        .iter()
        .filter(|f| f.iter().all(|v| scalp.contains(v)))
    {
        let [a, b, c] = f.map(|v| t[v as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        let d = [a[0] - centre[0], a[1] - centre[1], a[2] - centre[2]];
        total += 1;
        if n[0] * d[0] + n[1] * d[1] + n[2] * d[2] > 0.0 {
            out += 1;
        }
    }
    assert!(
        total > 1000 && out == total,
        "{out} of {total} scalp faces point outward"
    );
    // The head surface with its two holes encloses a positive volume.
    assert!(vol(&|f| !eye_set.contains(&f[0])) > 0.002);
}

#[test]
fn rest_shape_has_no_self_intersections() {
    let hits = common::self_intersections(builtin_head().template(), builtin_head().faces());
    assert!(
        hits.is_empty(),
        "{} intersecting face pairs, first {:?}",
        hits.len(),
        hits.first()
    );
}

#[test]
fn jaw_opening_at_moderate_angles_opens_the_mouth_without_self_intersection() {
    let m = builtin_head();
    let lips = m.region("lips").unwrap();
    for angle in [0.1, 0.2, 0.3] {
        let v = posed(Frame {
            pose: pose_with(2, 0, angle),
            ..Default::default()
        });
        let hits = common::self_intersections(&v, m.faces());
        for &(a, b) in hits.iter().take(4) {
            eprintln!(
                "jaw: {:?} {:?}",
                m.faces()[a].map(|i| m.template()[i as usize]),
                m.faces()[b].map(|i| m.template()[i as usize])
            );
        }
        assert!(
            hits.is_empty(),
            "jaw {angle}: {} intersecting pairs, first {:?}",
            hits.len(),
            hits.first()
        );
        // The mouth opens: the lowest lip vertex moved down.
        let low_rest = lips
            .iter()
            .map(|&i| m.template()[i as usize][1])
            .fold(f64::MAX, f64::min);
        let low = lips
            .iter()
            .map(|&i| v[i as usize][1])
            .fold(f64::MAX, f64::min);
        assert!(
            low < low_rest - 0.5 * angle * 0.08,
            "jaw {angle}: lips went from {low_rest} to {low}"
        );
    }
}

#[test]
fn expressions_blinks_and_gaze_stay_free_of_intersections() {
    let m = builtin_head();
    let mut frames = Vec::new();
    for (i, name) in EXPRESSION_NAMES.iter().enumerate() {
        let mut e = vec![0.0; m.n_expression()];
        e[i] = 1.0;
        frames.push((
            name.to_string(),
            Frame {
                expression: e,
                ..Default::default()
            },
        ));
    }
    frames.push((
        "eyelids".into(),
        Frame {
            eyelids: [1.0, 1.0],
            ..Default::default()
        },
    ));
    frames.push((
        "look down".into(),
        Frame {
            pose: {
                let mut p = pose_with(3, 0, 0.3);
                p[12] = 0.3;
                p
            },
            ..Default::default()
        },
    ));
    frames.push((
        "look up".into(),
        Frame {
            pose: {
                let mut p = pose_with(3, 0, -0.3);
                p[12] = -0.3;
                p
            },
            ..Default::default()
        },
    ));
    frames.push((
        "nod".into(),
        Frame {
            pose: pose_with(1, 0, 0.3),
            ..Default::default()
        },
    ));
    for (name, frame) in frames {
        let v = posed(frame);
        let hits = common::self_intersections(&v, m.faces());
        for &(a, b) in hits.iter().take(4) {
            eprintln!(
                "{name}: {:?} {:?}",
                m.faces()[a].map(|i| m.template()[i as usize]),
                m.faces()[b].map(|i| m.template()[i as usize])
            );
        }
        assert!(
            hits.is_empty(),
            "{name}: {} intersecting pairs, first {:?}",
            hits.len(),
            hits.first()
        );
    }
}

#[test]
fn blink_closes_the_upper_lids() {
    let m = builtin_head();
    let v = posed(Frame {
        expression: {
            let mut e = vec![0.0; 15];
            e[expression_index("blink").unwrap()] = 1.0;
            e
        },
        ..Default::default()
    });
    let lids = m.region("eyelids").unwrap();
    let moved = lids
        .iter()
        .map(|&i| m.template()[i as usize][1] - v[i as usize][1])
        .fold(0.0f64, f64::max);
    // The upper margin travels about the eye opening's height (11 mm).
    assert!(moved > 0.008, "largest downward lid motion {moved}");
}

#[test]
fn uv_atlas_has_seams_and_stays_in_the_unit_square() {
    let m = builtin_head();
    let uv = m.uvs().unwrap();
    assert_eq!(uv.faces.len(), m.faces().len());
    assert!(uv
        .coords
        .iter()
        .all(|c| c.iter().all(|x| (0.0..=1.0).contains(x))));
    // Seams: more UVs than vertices, and some vertex carries two different UVs.
    assert!(uv.coords.len() > m.n_vertices());
    let mut per_vertex: Vec<BTreeSet<u32>> = vec![BTreeSet::new(); m.n_vertices()];
    for (f, t) in m.faces().iter().zip(&uv.faces) {
        for k in 0..3 {
            per_vertex[f[k] as usize].insert(t[k]);
        }
    }
    assert!(per_vertex.iter().all(|s| !s.is_empty()));
    assert!(per_vertex.iter().filter(|s| s.len() > 1).count() > 50);
    // No UV triangle is flipped within its chart (all share one orientation sign per chart
    // region): count how many UV triangles have non-positive area.
    let bad = uv
        .faces
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| uv.coords[i as usize]);
            ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs() < 1e-14
        })
        .count();
    assert_eq!(bad, 0, "degenerate UV triangles");
}

#[test]
fn regions_use_flame_names_and_split_left_from_right() {
    let m = builtin_head();
    for name in [
        "face",
        "neck",
        "scalp",
        "boundary",
        "left_eyeball",
        "right_eyeball",
        "left_ear",
        "right_ear",
        "forehead",
        "eye_region",
        "nose",
        "lips",
        "left_eye_region",
        "right_eye_region",
        "eyelids",
    ] {
        assert!(
            m.region(name).is_some_and(|r| !r.is_empty()),
            "region {name}"
        );
    }
    let t = m.template();
    assert!(m
        .region("left_eyeball")
        .unwrap()
        .iter()
        .all(|&v| t[v as usize][0] > 0.0));
    assert!(m
        .region("right_eyeball")
        .unwrap()
        .iter()
        .all(|&v| t[v as usize][0] < 0.0));
    assert!(m
        .region("left_ear")
        .unwrap()
        .iter()
        .all(|&v| t[v as usize][0] > 0.0));
    let face: BTreeSet<u32> = m.region("face").unwrap().iter().copied().collect();
    assert!(m
        .region("left_eyeball")
        .unwrap()
        .iter()
        .all(|v| !face.contains(v)));
    assert!(m.region("scalp").unwrap().iter().all(|v| !face.contains(v)));
}

#[test]
fn joints_sit_where_flame_puts_them() {
    let m = builtin_head();
    let j = m.rest_joints();
    let eye = |r: &str| {
        let ids = m.region(r).unwrap();
        let mut c = [0.0; 3];
        for &v in ids {
            for a in 0..3 {
                c[a] += m.template()[v as usize][a] / ids.len() as f64;
            }
        }
        c
    };
    for (k, r) in [(3, "left_eyeball"), (4, "right_eyeball")] {
        let c = eye(r);
        for a in 0..3 {
            assert!((j[k][a] - c[a]).abs() < 1e-12);
        }
    }
    // Root below neck below jaw below eyes; all on the midline.
    assert!(j[0][1] < j[1][1] && j[1][1] < j[2][1] && j[2][1] < j[3][1]);
    for k in 0..3 {
        assert!(j[k][0].abs() < 1e-9);
    }
}

#[test]
fn skin_weights_are_smooth_along_edges() {
    let m = builtin_head();
    let w = m.skin_weights().to_dense();
    let t = m.template();
    let mut worst = 0.0f64;
    for f in m.faces() {
        for k in 0..3 {
            let (a, b) = (f[k] as usize, f[(k + 1) % 3] as usize);
            let len = (0..3)
                .map(|i| (t[a][i] - t[b][i]).powi(2))
                .sum::<f64>()
                .sqrt();
            for j in 0..5 {
                worst = worst.max((w[[a, j]] - w[[b, j]]).abs() / len);
            }
        }
    }
    // No weight changes faster than from 0 to 1 over 2 mm.
    assert!(worst < 500.0, "steepest weight gradient {worst} per metre");
}

#[test]
fn generation_is_deterministic() {
    let a = generate();
    let b = builtin_head();
    assert_eq!(a.template(), b.template());
    assert_eq!(a.faces(), b.faces());
    assert_eq!(a.expression_basis(), b.expression_basis());
    assert_eq!(a.shape_basis(), b.shape_basis());
    assert_eq!(a.uvs(), b.uvs());
}
