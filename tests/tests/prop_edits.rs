//! Property tests: random meshes followed by random sequences of split / flip / collapse /
//! delete / compact keep `validate()` true, change the element counts exactly as topology says,
//! leave the mesh untouched when an edit is refused, and carry attributes by their rules.

use meshcore::generate::{self, Triangles};
use meshcore::{AttributeRule, EdgeId, EditError, FaceId, HalfedgeId, Mesh};
use proptest::prelude::*;

/// A grid with a rectangular hole of quads removed (the hole stays manifold).
fn grid_with_hole(nx: usize, ny: usize, hole: (usize, usize, usize, usize)) -> Triangles {
    let (v, f) = generate::grid(nx, ny);
    let (i0, j0, w, h) = hole;
    let faces = f
        .into_iter()
        .enumerate()
        .filter(|(k, _)| {
            let q = k / 2;
            let (i, j) = (q % nx, q / nx);
            !(i >= i0 && i < i0 + w && j >= j0 && j < j0 + h)
        })
        .map(|(_, t)| t)
        .collect();
    (v, faces)
}

fn tetrahedron() -> Triangles {
    (
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
    )
}

fn base_mesh() -> impl Strategy<Value = (String, Triangles)> {
    prop_oneof![
        (2usize..8, 2usize..8)
            .prop_map(|(nx, ny)| (format!("grid {nx}x{ny}"), generate::grid(nx, ny))),
        (5usize..9, 5usize..9, 1usize..3, 1usize..3).prop_map(|(nx, ny, w, h)| {
            (
                format!("grid {nx}x{ny} hole {w}x{h}"),
                grid_with_hole(nx, ny, (2, 2, w, h)),
            )
        }),
        (0u32..3).prop_map(|l| (format!("icosphere {l}"), generate::icosphere(l))),
        (3usize..7, 3usize..7).prop_map(|(n, m)| (format!("torus {n}x{m}"), generate::torus(n, m))),
        Just(("tetrahedron".to_string(), tetrahedron())),
        Just((
            "triangle".to_string(),
            (
                vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                vec![[0, 1, 2]]
            )
        )),
        (2usize..5, 0u32..2).prop_map(|(n, l)| {
            let parts = [
                generate::grid(n, n),
                generate::icosphere(l),
                tetrahedron(),
                generate::torus(3, 4),
            ];
            (
                "multi-component".to_string(),
                generate::concat(&parts, 10.0),
            )
        }),
    ]
}

#[derive(Debug, Clone)]
enum Op {
    Split(u32, f64),
    Flip(u32),
    Collapse(u32, f64),
    Delete(u32),
    Compact,
    CompactByMoving,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (any::<u32>(), 0.0f64..=1.0).prop_map(|(e, t)| Op::Split(e, t)),
        3 => any::<u32>().prop_map(Op::Flip),
        4 => (any::<u32>(), prop_oneof![Just(0.0), Just(0.5), Just(1.0), 0.0f64..=1.0]).prop_map(|(h, t)| Op::Collapse(h, t)),
        1 => any::<u32>().prop_map(Op::Delete),
        1 => Just(Op::Compact),
        1 => Just(Op::CompactByMoving),
    ]
}

/// Counts that topology theory predicts for each edit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Counts {
    v: usize,
    e: usize,
    f: usize,
    loops: usize,
    components: usize,
}

fn counts(m: &Mesh) -> Counts {
    Counts {
        v: m.n_vertices(),
        e: m.n_edges(),
        f: m.n_faces(),
        loops: m.boundary_loops().len(),
        components: m.connected_components().count,
    }
}

fn pick<T>(items: Vec<T>, k: u32) -> Option<T> {
    if items.is_empty() {
        None
    } else {
        let n = items.len();
        items.into_iter().nth(k as usize % n)
    }
}

fn build(tris: Triangles) -> Mesh {
    let mut m = Mesh::from_triangles(tris.0.clone(), &tris.1).expect("generated meshes are valid");
    // A vertex attribute that must always equal the position (positions and Interpolate
    // attributes are combined with the same weights), and a discrete one copied by splits.
    let pos = m.positions().to_vec();
    m.vertex_attributes_mut()
        .insert_values("pos", pos, [0.0; 3], AttributeRule::Interpolate)
        .unwrap();
    let ids: Vec<u32> = (0..m.vertex_capacity() as u32).collect();
    m.vertex_attributes_mut()
        .insert_values("id", ids, u32::MAX, AttributeRule::Copy)
        .unwrap();
    let n = m.face_capacity();
    m.face_attributes_mut()
        .insert_values(
            "source",
            (0..n as u32).collect(),
            u32::MAX,
            AttributeRule::Copy,
        )
        .unwrap();
    m
}

fn check_attributes(m: &Mesh) -> Result<(), TestCaseError> {
    let pos = m.vertex_attributes().get::<[f64; 3]>("pos").unwrap();
    for v in m.vertices() {
        let p = m.position(v);
        for k in 0..3 {
            prop_assert!(
                (pos[v.index()][k] - p[k]).abs() <= 1e-9 * (1.0 + p[k].abs()),
                "pos attribute drifted at {v:?}"
            );
        }
    }
    let src = m.face_attributes().get::<u32>("source").unwrap();
    for f in m.faces() {
        prop_assert!(src[f.index()] != u32::MAX, "face {f:?} lost its source");
    }
    Ok(())
}

/// Every live face as (source attribute, corner positions from the smallest), sorted: what
/// must survive any renumbering.
fn face_multiset(m: &Mesh) -> Vec<(u32, [[u64; 3]; 3])> {
    let src = m.face_attributes().get::<u32>("source").unwrap();
    let mut out: Vec<(u32, [[u64; 3]; 3])> = m
        .faces()
        .map(|f| {
            let p = m.face_vertices(f).map(|v| m.position(v).map(f64::to_bits));
            let k = (0..3).min_by_key(|&k| p[k]).unwrap();
            (src[f.index()], [p[k], p[(k + 1) % 3], p[(k + 2) % 3]])
        })
        .collect();
    out.sort_unstable();
    out
}

fn apply(m: &mut Mesh, op: &Op) -> Result<(), TestCaseError> {
    let before = counts(m);
    let snapshot = format!("{m:?}");
    let refused = |m: &Mesh, r: Result<(), EditError>| -> Result<bool, TestCaseError> {
        match r {
            Ok(()) => Ok(false),
            Err(EditError::NotAllowed(_)) => {
                prop_assert_eq!(
                    &format!("{m:?}"),
                    &snapshot,
                    "a refused edit changed the mesh"
                );
                Ok(true)
            }
            Err(e) => Err(TestCaseError::fail(format!("unexpected error {e}"))),
        }
    };
    match *op {
        Op::Split(k, t) => {
            let Some(e) = pick(m.edges().collect::<Vec<EdgeId>>(), k) else {
                return Ok(());
            };
            let boundary = m.is_boundary_edge(e);
            let area = m.total_area();
            m.split_edge(e, t)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let after = counts(m);
            let (de, df) = if boundary { (2, 1) } else { (3, 2) };
            prop_assert_eq!(
                after,
                Counts {
                    v: before.v + 1,
                    e: before.e + de,
                    f: before.f + df,
                    ..before
                }
            );
            prop_assert!(
                (m.total_area() - area).abs() <= 1e-9 * area.max(1.0),
                "split changed the area"
            );
        }
        Op::Flip(k) => {
            let Some(e) = pick(m.edges().collect::<Vec<EdgeId>>(), k) else {
                return Ok(());
            };
            let r = m.flip_edge(e);
            refused(m, r)?;
            prop_assert_eq!(counts(m), before);
        }
        Op::Collapse(k, t) => {
            let Some(h) = pick(m.halfedges().collect::<Vec<HalfedgeId>>(), k) else {
                return Ok(());
            };
            let boundary = m.is_boundary_edge(h.edge());
            let r = m.collapse_edge_at(h, t).map(|_| ());
            if !refused(m, r)? {
                let (de, df) = if boundary { (2, 1) } else { (3, 2) };
                prop_assert_eq!(
                    counts(m),
                    Counts {
                        v: before.v - 1,
                        e: before.e - de,
                        f: before.f - df,
                        ..before
                    }
                );
            }
        }
        Op::Delete(k) => {
            let Some(f) = pick(m.faces().collect::<Vec<FaceId>>(), k) else {
                return Ok(());
            };
            let boundary_edges = m
                .face_corners(f)
                .iter()
                .filter(|h| m.is_boundary_halfedge(h.twin()))
                .count();
            let r = m.delete_face(f);
            if !refused(m, r)? {
                let after = counts(m);
                prop_assert_eq!(
                    (after.v, after.e, after.f),
                    (before.v, before.e - boundary_edges, before.f - 1)
                );
            }
        }
        Op::CompactByMoving => {
            let faces = face_multiset(m);
            let old = m.clone();
            let moves = m.compact_by_moving();
            prop_assert_eq!(counts(m), before);
            prop_assert!(!m.has_garbage());
            prop_assert_eq!(face_multiset(m), faces);
            // Only elements from above the live count move, into deleted slots below it.
            for &(from, to) in &moves.vertices {
                prop_assert!(to < from && (from as usize) >= m.n_vertices());
                prop_assert!(!old.is_valid_vertex(meshcore::VertexId(to)));
                prop_assert_eq!(
                    m.position(meshcore::VertexId(to)),
                    old.position(meshcore::VertexId(from))
                );
            }
            for &(from, to) in &moves.faces {
                prop_assert!(to < from && (from as usize) >= m.n_faces());
                prop_assert!(!old.is_valid_face(FaceId(to)));
            }
            for &(from, to) in &moves.edges {
                prop_assert!(to < from && (from as usize) >= m.n_edges());
                prop_assert!(!old.is_valid_edge(EdgeId(to)));
            }
            // Elements that did not move keep their slot.
            for v in m.vertices() {
                if !moves.vertices.iter().any(|&(_, to)| to == v.0) {
                    prop_assert_eq!(m.position(v), old.position(v));
                }
            }
        }
        Op::Compact => {
            let (v, f) = m.to_triangles();
            let maps = m.compact();
            prop_assert_eq!(counts(m), before);
            prop_assert!(!m.has_garbage());
            prop_assert_eq!(m.to_triangles(), (v, f));
            prop_assert_eq!(
                maps.vertices.iter().filter(|v| v.is_valid()).count(),
                m.n_vertices()
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn random_edits_keep_every_invariant((name, tris) in base_mesh(), ops in prop::collection::vec(op(), 1..60)) {
        let mut m = build(tris);
        prop_assert!(m.validate().is_ok(), "{name}: base mesh invalid");
        for (i, op) in ops.iter().enumerate() {
            apply(&mut m, op)?;
            if let Err(e) = m.validate() {
                return Err(TestCaseError::fail(format!("{name}: after op {i} {op:?}: {e}")));
            }
            check_attributes(&m)?;
        }
    }

    #[test]
    fn splits_and_flips_keep_uv_sub_triangles(nx in 2usize..7, ny in 2usize..7, ops in prop::collection::vec((any::<bool>(), any::<u32>(), 0.05f64..0.95), 1..60)) {
        // On a planar grid with per-corner uv = xy, splits interpolate corners exactly and flips
        // copy corners of the same vertex, so every corner's uv must stay equal to its vertex's xy.
        let (v, f) = generate::grid(nx, ny);
        let mut m = Mesh::from_triangles(v, &f).unwrap();
        m.corner_attributes_mut().insert::<[f64; 2]>("uv", [f64::NAN; 2], AttributeRule::Interpolate).unwrap();
        let corners: Vec<_> = m.faces().flat_map(|f| m.face_corners(f)).collect();
        for h in corners {
            let p = m.position(m.to_vertex(h));
            m.corner_attributes_mut().get_mut::<[f64; 2]>("uv").unwrap()[h.index()] = [p[0], p[1]];
        }
        for (split, k, t) in ops {
            let Some(e) = pick(m.edges().collect::<Vec<EdgeId>>(), k) else { continue };
            if split {
                m.split_edge(e, t).unwrap();
            } else {
                let _ = m.flip_edge(e);
            }
            prop_assert!(m.validate().is_ok());
        }
        let uv = m.corner_attributes().get::<[f64; 2]>("uv").unwrap();
        for f in m.faces() {
            for h in m.face_corners(f) {
                let p = m.position(m.to_vertex(h));
                prop_assert!((uv[h.index()][0] - p[0]).abs() < 1e-12 && (uv[h.index()][1] - p[1]).abs() < 1e-12,
                    "corner {h:?} uv {:?} differs from its vertex {:?}", uv[h.index()], p);
            }
        }
    }
}

#[test]
fn tetrahedron_refuses_every_collapse() {
    let m = build(tetrahedron());
    for h in m.halfedges() {
        let mut c = m.clone();
        assert!(
            matches!(c.collapse_edge(h), Err(EditError::NotAllowed(_))),
            "{h:?} collapsed"
        );
    }
}

#[test]
fn octahedron_collapse_gives_a_valid_closed_mesh() {
    // An octahedron has 6 vertices; collapsing one edge leaves 5 vertices, 9 edges, 6 faces.
    let v = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let f = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    let mut m = Mesh::from_triangles(v, &f).unwrap();
    let h = m
        .find_halfedge(meshcore::VertexId(0), meshcore::VertexId(2))
        .unwrap();
    m.collapse_edge(h).unwrap();
    m.validate().unwrap();
    assert_eq!((m.n_vertices(), m.n_edges(), m.n_faces()), (5, 9, 6));
    assert_eq!(m.euler_characteristic(), 2);
    // A second collapse of an edge at the valence-3 vertex would double a triangle.
    assert!(m.signed_volume() > 0.0);
}
