//! Property tests of isotropic remeshing: random icospheres, tori and grids with holes, noisy
//! positions, random target lengths, locked sets, feature angles and adaptive sizing keep every
//! output invariant: `validate()`, the Euler characteristic, the components and the boundary
//! loops of the input; faces flat by the default degeneracy test counted in the report, and
//! none left where nothing is locked; provenance rows non-negative and summing to 1,
//! `V_out = P V_in` (every output vertex lies on the input surface), locked vertices unchanged,
//! boundary vertices on the input boundary, boundary corners kept.

use meshcore::generate::{self, Triangles};
use meshcore::remesh::isotropic::{
    isotropic_remesh, AdaptiveSizing, IsotropicParams, IsotropicRemesh, Relaxation,
};
use meshcore::{FaceId, Mesh, VertexId};
use meshlam_tests::check_provenance_rows;
use proptest::prelude::*;
use std::collections::HashSet;

/// A grid with some interior faces removed (holes), compacted.
fn holed_grid(nx: usize, ny: usize, holes: &[u16]) -> Triangles {
    let (v, f) = generate::grid(nx, ny);
    let mut m = Mesh::from_triangles(v, &f).unwrap();
    for &h in holes {
        let f = FaceId(h as u32 % m.face_capacity() as u32);
        if m.is_valid_face(f) && m.n_faces() > 4 {
            let _ = m.delete_face(f);
        }
    }
    m.delete_isolated_vertices();
    m.compact();
    m.to_triangles()
}

fn base() -> impl Strategy<Value = Triangles> {
    prop_oneof![
        (1u32..4).prop_map(generate::icosphere),
        (4usize..12, 3usize..8).prop_map(|(a, b)| generate::torus(a, b)),
        (
            3usize..9,
            3usize..9,
            prop::collection::vec(any::<u16>(), 0..4)
        )
            .prop_map(|(a, b, h)| holed_grid(a, b, &h)),
        Just(generate::concat(
            &[generate::icosphere(1), generate::grid(3, 3)],
            3.0
        )),
    ]
}

#[derive(Debug, Clone)]
struct Case {
    mesh: Triangles,
    noise: Vec<[f64; 3]>,
    noise_scale: f64,
    factor: f64,
    iterations: usize,
    locked: Vec<u16>,
    feature: Option<f64>,
    adaptive: bool,
    project: bool,
    uniform: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        base(),
        prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 1..64),
        0.0f64..0.3,
        0.4f64..3.0,
        0usize..4,
        prop::collection::vec(any::<u16>(), 0..6),
        prop::option::of(20.0f64..80.0),
        any::<bool>(),
        prop::bool::weighted(0.85),
        any::<bool>(),
    )
        .prop_map(
            |(
                mesh,
                noise,
                noise_scale,
                factor,
                iterations,
                locked,
                feature,
                adaptive,
                project,
                uniform,
            )| Case {
                mesh,
                noise,
                noise_scale,
                factor,
                iterations,
                locked,
                feature,
                adaptive,
                project,
                uniform,
            },
        )
}

fn mean_edge(m: &Mesh) -> f64 {
    m.edges().map(|e| m.edge_length(e)).sum::<f64>() / m.n_edges() as f64
}

/// The input mesh of a case: the base with noise along random directions, scaled by the mean
/// edge length.
fn input(c: &Case) -> Mesh {
    let (v, f) = &c.mesh;
    let clean = Mesh::from_triangles(v.clone(), f).unwrap();
    let s = c.noise_scale * mean_edge(&clean);
    let noisy: Vec<[f64; 3]> = v
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let n = c.noise[i % c.noise.len()];
            [p[0] + s * n[0], p[1] + s * n[1], p[2] + s * n[2]]
        })
        .collect();
    Mesh::from_triangles(noisy, f).unwrap()
}

/// The input boundary vertices with two boundary edges where the boundary turns by more than
/// the angle whose cosine is `corner_cos`.
fn boundary_corners(m: &Mesh, corner_cos: f64) -> Vec<VertexId> {
    m.vertices()
        .filter(|&v| {
            let others: Vec<[f64; 3]> = m
                .outgoing_halfedges(v)
                .filter(|&h| m.is_boundary_edge(h.edge()))
                .map(|h| m.position(m.to_vertex(h)))
                .collect();
            if others.len() != 2 {
                return false;
            }
            let p = m.position(v);
            let d1: Vec<f64> = (0..3).map(|k| p[k] - others[0][k]).collect();
            let d2: Vec<f64> = (0..3).map(|k| others[1][k] - p[k]).collect();
            let dot: f64 = (0..3).map(|k| d1[k] * d2[k]).sum();
            let n = (d1.iter().map(|x| x * x).sum::<f64>() * d2.iter().map(|x| x * x).sum::<f64>())
                .sqrt();
            dot < corner_cos * n
        })
        .collect()
}

fn check(
    c: &Case,
    m: &Mesh,
    params: &IsotropicParams,
    out: &IsotropicRemesh,
) -> Result<(), TestCaseError> {
    let o = &out.mesh;
    prop_assert!(o.validate().is_ok(), "{:?}", o.validate());
    prop_assert_eq!(o.euler_characteristic(), m.euler_characteristic());
    prop_assert_eq!(
        o.connected_components().count,
        m.connected_components().count
    );
    prop_assert_eq!(o.boundary_loops().len(), m.boundary_loops().len());
    // Flat faces are counted, and none is left where nothing is locked.
    let flat = meshcore::degeneracy::AreaTolerance::default();
    let flat_faces: Vec<_> = o
        .faces()
        .filter(|&f| {
            let [a, b, c] = o.face_vertices(f).map(|x| o.position(x));
            flat.is_degenerate(a, b, c)
        })
        .collect();
    prop_assert_eq!(out.report.flat_faces, flat_faces.len());
    if !params.locked.contains(&true) {
        prop_assert!(flat_faces.is_empty(), "flat faces {:?}", flat_faces);
    }
    prop_assert_eq!(out.face_provenance.len(), o.n_faces());
    prop_assert!(out
        .face_provenance
        .iter()
        .all(|&f| (f as usize) < m.n_faces()));

    let vin = m.positions();
    let p = &out.provenance;
    prop_assert_eq!((p.rows(), p.cols()), (o.n_vertices(), m.n_vertices()));
    // Rows sum to 1 and are non-negative; with projection on, P V_in is the output (P holds
    // the barycentric location on the input surface).
    let projected = params.project.then(|| &o.positions()[..o.n_vertices()]);
    check_provenance_rows(p, vin, projected, 1e-9).map_err(TestCaseError::fail)?;
    let boundary_in: HashSet<(u32, u32)> = m
        .edges()
        .filter(|&e| m.is_boundary_edge(e))
        .map(|e| {
            let [a, b] = m.edge_vertices(e);
            (a.0.min(b.0), a.0.max(b.0))
        })
        .collect();
    let boundary_vertices: HashSet<u32> = boundary_in.iter().flat_map(|&(a, b)| [a, b]).collect();
    let mut locked_seen = 0;
    for (r, row) in p.outer_iterator().enumerate() {
        prop_assert!(row.nnz() >= 1 && row.nnz() <= 3);
        let q = o.position(meshcore::VertexId(r as u32));
        if row.nnz() == 1 {
            let (col, _) = row.iter().next().unwrap();
            if params.locked.get(col).copied().unwrap_or(false) {
                locked_seen += 1;
                prop_assert_eq!(q, vin[col], "locked vertex {} moved", col);
            }
        }
        if o.is_boundary_vertex(meshcore::VertexId(r as u32))
            && !o.is_isolated(meshcore::VertexId(r as u32))
        {
            let cols: Vec<u32> = row.iter().map(|(c, _)| c as u32).collect();
            match cols.as_slice() {
                [a] => prop_assert!(
                    boundary_vertices.contains(a),
                    "boundary vertex {} from interior {}",
                    r,
                    a
                ),
                [a, b] => prop_assert!(
                    boundary_in.contains(&(*a.min(b), *a.max(b))),
                    "boundary vertex {} not on an input boundary edge",
                    r
                ),
                _ => prop_assert!(false, "boundary vertex {} inside an input face", r),
            }
        }
    }
    let locked_in = params.locked.iter().filter(|&&l| l).count();
    prop_assert_eq!(
        locked_seen,
        locked_in,
        "every locked vertex is kept as itself"
    );
    // Without feature lines, a boundary corner (the boundary turns there by more than 45
    // degrees) stays where it is, unless the sliver pass may merge it into a corner closer
    // than a tenth of the largest target length.
    if c.feature.is_none() {
        let corners = boundary_corners(m, 45f64.to_radians().cos());
        let largest = params.adaptive.map_or(params.target_edge, |a| a.max_edge);
        for &v in &corners {
            let p = m.position(v);
            let merge_candidate = corners.iter().any(|&w| {
                w != v && {
                    let q = m.position(w);
                    let d: f64 = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum();
                    d.sqrt() < 0.1 * largest
                }
            });
            if !merge_candidate {
                prop_assert!(
                    o.vertices().any(|x| o.position(x) == p),
                    "boundary corner {:?} at {:?} is gone",
                    v,
                    p
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn remeshing_keeps_invariants(c in case()) {
        let m = input(&c);
        let l = c.factor * mean_edge(&m);
        let mut params = IsotropicParams::new(l);
        params.iterations = c.iterations;
        params.feature_angle_deg = c.feature;
        params.project = c.project;
        if c.uniform {
            params.relaxation = Relaxation::Uniform;
        }
        if c.adaptive {
            params.adaptive = Some(AdaptiveSizing::new(0.5 * l, 2.0 * l, 0.1 * l));
        }
        if !c.locked.is_empty() {
            let n = m.vertex_capacity();
            let mut locked = vec![false; n];
            for &i in &c.locked {
                locked[i as usize % n] = true;
            }
            params.locked = locked;
        }
        let out = isotropic_remesh(&m, &params).unwrap();
        check(&c, &m, &params, &out)?;
    }
}
