//! Property tests of the continuous remeshing step (Palfinger 2022): every step keeps a valid
//! two-manifold with the same Euler characteristic on closed meshes, an exact row-stochastic
//! provenance matrix, averaged vertex attributes and untouched locked vertices; repeated steps
//! with a uniform reference length bring the edge lengths into `[0.5 ref, 1.5 ref]`.

use meshcore::generate::{self, Triangles};
use meshcore::remesh::continuous::{continuous_remesh_step, ContinuousParams, EdgeLength};
use meshcore::{AttributeRule, Mesh};
use meshlam_tests::check_provenance_rows;
use proptest::prelude::*;

fn closed_base() -> impl Strategy<Value = Triangles> {
    prop_oneof![
        (0u32..3).prop_map(generate::icosphere),
        (3usize..8, 3usize..8).prop_map(|(a, b)| generate::torus(a, b)),
    ]
}

fn any_base() -> impl Strategy<Value = Triangles> {
    prop_oneof![
        (2usize..7, 2usize..7).prop_map(|(a, b)| generate::grid(a, b)),
        closed_base(),
    ]
}

/// Mean edge length of a mesh.
fn mean_edge(m: &Mesh) -> f64 {
    m.edges().map(|e| m.edge_length(e)).sum::<f64>() / m.n_edges() as f64
}

fn check_provenance(
    input: &[[f64; 3]],
    step: &meshcore::remesh::continuous::ContinuousStep,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(step.provenance.rows(), step.mesh.n_vertices());
    check_provenance_rows(
        &step.provenance,
        input,
        Some(&step.mesh.positions()[..step.mesh.n_vertices()]),
        1e-12,
    )
    .map_err(TestCaseError::fail)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn a_step_keeps_every_invariant(tris in any_base(), factor in 0.2f64..2.0, noise in prop::collection::vec(-0.3f64..0.3, 64)) {
        // Random vertex moves fold some faces; the reference length is a fraction of the mean edge.
        let v: Vec<[f64; 3]> = tris.0.iter().enumerate().map(|(i, p)| {
            let n = noise[i % noise.len()];
            [p[0] + n * 0.3, p[1] - n * 0.2, p[2] + n * 0.1]
        }).collect();
        let mut mesh = Mesh::from_triangles(v.clone(), &tris.1).unwrap();
        // A vertex attribute equal to x: after the step it must equal each vertex's x (averaged
        // exactly like the positions).
        let xs: Vec<f64> = v.iter().map(|p| p[0]).collect();
        mesh.vertex_attributes_mut().insert_values("x", xs, 0.0, AttributeRule::Interpolate).unwrap();
        let r = factor * mean_edge(&mesh);
        let step = continuous_remesh_step(&mesh, &ContinuousParams::new(EdgeLength::Uniform(r))).unwrap();
        prop_assert!(step.mesh.validate().is_ok(), "{:?}", step.mesh.validate());
        prop_assert!(step.mesh.vertices().all(|w| step.mesh.is_manifold_vertex(w)));
        if step.mesh.boundary_loops().is_empty() && mesh.boundary_loops().is_empty() {
            prop_assert_eq!(step.mesh.euler_characteristic(), mesh.euler_characteristic());
        }
        prop_assert_eq!(step.face_provenance.len(), step.mesh.n_faces());
        prop_assert_eq!(step.edge_length.len(), step.mesh.n_vertices());
        prop_assert!(step.edge_length.iter().all(|&l| (l - r).abs() <= 1e-12 * r));
        check_provenance(&v, &step)?;
        let x = step.mesh.vertex_attributes().get::<f64>("x").unwrap();
        for w in step.mesh.vertices() {
            prop_assert!((x[w.index()] - step.mesh.position(w)[0]).abs() <= 1e-12);
        }
    }

    #[test]
    fn closed_meshes_keep_their_euler_characteristic(tris in closed_base(), factor in 0.2f64..2.0) {
        let mesh = Mesh::from_triangles(tris.0.clone(), &tris.1).unwrap();
        let r = factor * mean_edge(&mesh);
        let step = continuous_remesh_step(&mesh, &ContinuousParams::new(EdgeLength::Uniform(r))).unwrap();
        step.mesh.validate().unwrap();
        prop_assert_eq!(step.mesh.euler_characteristic(), mesh.euler_characteristic());
        prop_assert_eq!(step.mesh.connected_components().count, 1);
    }

    #[test]
    fn locked_vertices_are_untouched(tris in any_base(), factor in 0.2f64..0.6, seed in any::<u64>()) {
        let mesh = Mesh::from_triangles(tris.0.clone(), &tris.1).unwrap();
        let n = tris.0.len();
        let locked: Vec<bool> = (0..n).map(|i| (seed >> (i % 64)) & 1 == 1).collect();
        let mut params = ContinuousParams::new(EdgeLength::Uniform(factor * mean_edge(&mesh)));
        params.locked = locked.clone();
        let step = continuous_remesh_step(&mesh, &params).unwrap();
        step.mesh.validate().unwrap();
        // Each locked vertex survives with its identity row, unmoved, and every edge between two
        // locked vertices is still there.
        let mut out_of = vec![None; n];
        for (r, row) in step.provenance.outer_iterator().enumerate() {
            if row.nnz() == 1 && row.data()[0] == 1.0 {
                out_of[row.indices()[0]] = Some(meshcore::VertexId(r as u32));
            }
        }
        for i in (0..n).filter(|&i| locked[i]) {
            let w = out_of[i].expect("locked vertex lost");
            prop_assert_eq!(step.mesh.position(w), tris.0[i]);
        }
        for e in mesh.edges() {
            let [a, b] = mesh.edge_vertices(e);
            if locked[a.index()] && locked[b.index()] {
                prop_assert!(step.mesh.find_halfedge(out_of[a.index()].unwrap(), out_of[b.index()].unwrap()).is_some());
            }
        }
    }
}

#[test]
fn repeated_uniform_steps_bring_edges_into_the_band() {
    // An icosphere of level 1 (edges about 0.6) remeshed towards ref = 0.12.
    let (v, f) = generate::icosphere(1);
    let mut mesh = Mesh::from_triangles(v, &f).unwrap();
    let r = 0.12;
    for _ in 0..12 {
        let step =
            continuous_remesh_step(&mesh, &ContinuousParams::new(EdgeLength::Uniform(r))).unwrap();
        step.mesh.validate().unwrap();
        mesh = step.mesh;
    }
    let (lo, hi) = mesh.edges().fold((f64::INFINITY, 0.0f64), |(lo, hi), e| {
        let l = mesh.edge_length(e);
        (lo.min(l), hi.max(l))
    });
    assert!(
        lo >= 0.5 * r && hi <= 1.5 * r,
        "edges in [{lo}, {hi}], band [{}, {}]",
        0.5 * r,
        1.5 * r
    );
    assert_eq!(mesh.euler_characteristic(), 2);
}

#[test]
fn bad_parameters_are_typed_errors() {
    let (v, f) = generate::grid(2, 2);
    let mesh = Mesh::from_triangles(v, &f).unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            continuous_remesh_step(&mesh, &ContinuousParams::new(EdgeLength::Uniform(bad)))
                .is_err()
        );
    }
    assert!(continuous_remesh_step(
        &mesh,
        &ContinuousParams::new(EdgeLength::PerVertex(vec![1.0; 2]))
    )
    .is_err());
    let mut p = ContinuousParams::new(EdgeLength::Uniform(1.0));
    p.locked = vec![true];
    assert!(continuous_remesh_step(&mesh, &p).is_err());
}

/// An 8 x 8 grid with corner attribute `uvc = [x, y, chart]`, chart 1 on the faces right of
/// x = 4 (a UV seam along x = 4), 0 elsewhere.
fn grid_with_charts() -> Mesh {
    let (v, f) = generate::grid(8, 8);
    let mut m = Mesh::from_triangles(v, &f).unwrap();
    let mut uvc = vec![[0.0; 3]; m.halfedge_capacity()];
    for f in m.faces().collect::<Vec<_>>() {
        let right = m.face_vertices(f).iter().all(|&v| m.position(v)[0] >= 4.0);
        for h in m.face_corners(f) {
            let p = m.position(m.to_vertex(h));
            uvc[h.index()] = [p[0], p[1], if right { 1.0 } else { 0.0 }];
        }
    }
    m.corner_attributes_mut()
        .insert_values("uvc", uvc, [0.0; 3], AttributeRule::Interpolate)
        .unwrap();
    m
}

#[test]
fn corners_stay_exact_and_on_their_side_of_a_uv_seam() {
    // Refining and coarsening steps: every corner keeps uvc = [x, y, chart of its face] exactly
    // (UV linear in the position, so interpolating corners like positions is exact), the seam
    // stays a straight line of edges at x = 4, and no face has corners of two charts.
    for l in [0.3, 1.2, 2.5, 4.0] {
        let mut m = grid_with_charts();
        let mut collapses = 0;
        for step in 0..4 {
            let s =
                continuous_remesh_step(&m, &ContinuousParams::new(EdgeLength::Uniform(l))).unwrap();
            collapses += s.report.collapses;
            m = s.mesh;
            m.validate().unwrap();
            let uvc = m.corner_attributes().get::<[f64; 3]>("uvc").unwrap();
            for f in m.faces() {
                let ps = m.face_vertices(f).map(|v| m.position(v));
                let right = ps.iter().all(|p| p[0] >= 4.0);
                assert!(
                    right || ps.iter().all(|p| p[0] <= 4.0),
                    "L {l} step {step}: face {f:?} crosses the seam"
                );
                for h in m.face_corners(f) {
                    let p = m.position(m.to_vertex(h));
                    let want = [p[0], p[1], if right { 1.0 } else { 0.0 }];
                    let got = uvc[h.index()];
                    assert!(
                        (0..3).all(|k| (got[k] - want[k]).abs() < 1e-9),
                        "L {l} step {step}: corner {h:?} {got:?}, want {want:?}"
                    );
                }
            }
            let seam_length: f64 = m
                .edges()
                .map(|e| m.edge_vertices(e).map(|v| m.position(v)))
                .filter(|[a, b]| a[0] == 4.0 && b[0] == 4.0)
                .map(|[a, b]| (a[1] - b[1]).abs())
                .sum();
            assert!(
                (seam_length - 8.0).abs() < 1e-9,
                "L {l} step {step}: seam {seam_length}"
            );
        }
        if l > 2.0 {
            assert!(collapses > 0, "L {l}: the coarsening collapsed nothing");
        }
    }
}
