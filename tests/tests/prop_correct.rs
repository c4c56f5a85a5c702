//! Property tests of the topology correction: random meshes deformed by random fields (smooth
//! stretches and spikes that fold triangles and stretch edges by 10x and more) keep every output
//! invariant, and the provenance matrices reproduce positions and corner attributes exactly.

use meshcore::generate::{self, Triangles};
use meshcore::remesh::{correct_topology, CorrectionParams};
use meshcore::Mesh;
use meshlam_tests::check_provenance_rows;
use proptest::prelude::*;

fn base() -> impl Strategy<Value = Triangles> {
    prop_oneof![
        (2usize..7, 2usize..7).prop_map(|(a, b)| generate::grid(a, b)),
        (0u32..3).prop_map(generate::icosphere),
        (3usize..7, 3usize..7).prop_map(|(a, b)| generate::torus(a, b)),
    ]
}

/// A deformation: a global stretch plus spikes along random directions at random vertices.
#[derive(Debug, Clone)]
struct Deformation {
    stretch: [f64; 3],
    spikes: Vec<(u32, [f64; 3])>,
}

fn deformation() -> impl Strategy<Value = Deformation> {
    (
        prop::array::uniform3(0.5f64..3.0),
        prop::collection::vec((any::<u32>(), prop::array::uniform3(-6.0f64..6.0)), 0..12),
    )
        .prop_map(|(stretch, spikes)| Deformation { stretch, spikes })
}

fn deform(v: &[[f64; 3]], d: &Deformation) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = v
        .iter()
        .map(|p| {
            [
                p[0] * d.stretch[0],
                p[1] * d.stretch[1],
                p[2] * d.stretch[2],
            ]
        })
        .collect();
    for &(i, off) in &d.spikes {
        let k = i as usize % out.len();
        for c in 0..3 {
            out[k][c] += off[c];
        }
    }
    out
}

fn check_provenance(
    input: &[[f64; 3]],
    out: &meshcore::remesh::Correction,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(out.provenance.rows(), out.mesh.n_vertices());
    check_provenance_rows(
        &out.provenance,
        input,
        Some(&out.mesh.positions()[..out.mesh.n_vertices()]),
        1e-12,
    )
    .map_err(TestCaseError::fail)
}

/// The output invariants of every correction: valid, two-manifold, no face below the area
/// tolerance, every unpinned edge at most `max_edge`, closed components outward.
fn check_output_invariants(
    input: &Mesh,
    out: &meshcore::remesh::Correction,
    params: &CorrectionParams,
) -> Result<(), TestCaseError> {
    let m = &out.mesh;
    prop_assert!(m.validate().is_ok(), "{:?}", m.validate());
    prop_assert!(m.vertices().all(|v| m.is_manifold_vertex(v)));
    let min_area = params.area_tolerance * params.max_edge * params.max_edge;
    let tiny = m.faces().filter(|&f| m.face_area(f) < min_area).count();
    prop_assert_eq!(
        tiny,
        0,
        "{} faces below the area tolerance: {:?}",
        tiny,
        out.report
    );
    // The import's default test finds no flat face either.
    let flat = m
        .faces()
        .filter(|&f| {
            let [a, b, c] = m.face_vertices(f).map(|v| m.position(v));
            meshcore::degeneracy::AreaTolerance::default().is_degenerate(a, b, c)
        })
        .count();
    prop_assert_eq!(flat, 0, "{} flat faces: {:?}", flat, out.report);
    prop_assert!(
        out.report.max_unlocked_edge_out <= params.max_edge,
        "edge {} > eps {}",
        out.report.max_unlocked_edge_out,
        params.max_edge
    );
    if input.boundary_loops().is_empty() && input.connected_components().count == 1 {
        // Closed inputs wound inward are re-wound; splits and in-face flips keep the volume, so
        // without fold or tiny-face repairs the output is outward.
        prop_assert_eq!(out.report.rewound_faces > 0, input.signed_volume() < 0.0);
        let r = &out.report;
        if r.folds_fixed_by_flip + r.folds_fixed_by_collapse + r.removed_faces == 0 {
            prop_assert!(m.signed_volume() > 0.0, "closed output wound inward");
        }
    }
    prop_assert_eq!(out.report.vertices_out, m.n_vertices());
    prop_assert_eq!(out.report.faces_out, m.n_faces());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("PC").ok().and_then(|s| s.parse().ok()).unwrap_or(200), ..ProptestConfig::default() })]

    #[test]
    fn deformed_meshes_keep_every_invariant(tris in base(), d in deformation(), eps in 0.5f64..1.5, use_reference in any::<bool>()) {
        let deformed = deform(&tris.0, &d);
        let mesh = Mesh::from_triangles(deformed.clone(), &tris.1).unwrap();
        let mut params = CorrectionParams::new(eps);
        if use_reference {
            params.reference = Some(tris.0.clone());
        }
        let out = correct_topology(&mesh, &params).unwrap();
        prop_assert!(out.mesh.validate().is_ok(), "{:?}", out.mesh.validate());
        check_output_invariants(&mesh, &out, &params)?;
        prop_assert_eq!(out.mesh.euler_characteristic(), mesh.euler_characteristic());
        prop_assert_eq!(out.mesh.boundary_loops().len(), mesh.boundary_loops().len());
        prop_assert_eq!(out.face_provenance.len(), out.mesh.n_faces());
        check_provenance(&deformed, &out)?;
    }

    #[test]
    fn split_only_corrections_keep_the_surface(nx in 2usize..6, ny in 2usize..6, sx in 1.0f64..12.0, sy in 1.0f64..12.0, eps in 0.3f64..1.0) {
        // A planar stretch folds nothing, so the correction only splits: the area, the Euler
        // characteristic and every vertex's place in its source face are kept exactly, and per-corner
        // uv = xy maps through the corner provenance onto the output positions.
        let (v, f) = generate::grid(nx, ny);
        let stretched: Vec<[f64; 3]> = v.iter().map(|p| [p[0] * sx, p[1] * sy, 0.0]).collect();
        let mesh = Mesh::from_triangles(stretched.clone(), &f).unwrap();
        let out = correct_topology(&mesh, &CorrectionParams::new(eps)).unwrap();
        prop_assert_eq!(out.report.folds_fixed_by_flip + out.report.folds_fixed_by_collapse + out.report.removed_faces, 0);
        let area_in = mesh.total_area();
        prop_assert!((out.mesh.total_area() - area_in).abs() <= 1e-12 * area_in);
        prop_assert_eq!(out.mesh.euler_characteristic(), mesh.euler_characteristic());
        prop_assert!(out.mesh.n_vertices() >= mesh.n_vertices());
        check_provenance(&stretched, &out)?;
        // Every output vertex lies on the input surface, in one input face: its row combines at
        // most three input vertices that are a vertex, an edge or a face of the input.
        let input_faces: std::collections::HashSet<[u32; 3]> = f.iter().map(|t| { let mut s = *t; s.sort(); s }).collect();
        for row in out.provenance.outer_iterator() {
            let cols: Vec<u32> = row.indices().iter().map(|&c| c as u32).collect();
            prop_assert!(cols.len() <= 3);
            let on_input = match cols.len() {
                1 => true,
                2 => mesh.find_halfedge(meshcore::VertexId(cols[0]), meshcore::VertexId(cols[1])).is_some(),
                _ => input_faces.contains(&[cols[0], cols[1], cols[2]]),
            };
            prop_assert!(on_input, "vertex combines {:?}, which is no input vertex, edge or face", cols);
        }
        // Corner uvs through the corner provenance.
        let input_uv: Vec<[f64; 2]> = f.iter().flat_map(|t| t.iter().map(|&i| [stretched[i as usize][0], stretched[i as usize][1]])).collect();
        for (i, face) in out.mesh.faces().enumerate() {
            for (k, vtx) in out.mesh.face_vertices(face).into_iter().enumerate() {
                let row = out.corner_provenance.outer_view(3 * i + k).unwrap();
                let mut uv = [0.0; 2];
                for (c, w) in row.iter() {
                    uv[0] += w * input_uv[c][0];
                    uv[1] += w * input_uv[c][1];
                }
                let p = out.mesh.position(vtx);
                prop_assert!((uv[0] - p[0]).abs() < 1e-9 && (uv[1] - p[1]).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn locked_vertices_never_move_and_their_edges_stay() {
    // A 6 x 6 grid whose 3 x 3 block of vertices around (2..=4, 2..=4) is locked (like the eyes)
    // while everything else is pushed away from the block by a factor of 4.
    let (v, f) = generate::grid(6, 6);
    let locked: Vec<bool> = v
        .iter()
        .map(|p| (2.0..=4.0).contains(&p[0]) && (2.0..=4.0).contains(&p[1]))
        .collect();
    let moved: Vec<[f64; 3]> = v
        .iter()
        .zip(&locked)
        .map(|(p, &l)| {
            if l {
                *p
            } else {
                [3.0 + 4.0 * (p[0] - 3.0), 3.0 + 4.0 * (p[1] - 3.0), 0.0]
            }
        })
        .collect();
    let mesh = Mesh::from_triangles(moved.clone(), &f).unwrap();
    let mut params = CorrectionParams::new(1.5);
    params.locked = locked.clone();
    let out = correct_topology(&mesh, &params).unwrap();
    out.mesh.validate().unwrap();
    assert!(out.report.splits > 0);
    assert_eq!(out.report.locked_long_edges, 0);
    assert!(out.report.max_edge_out <= 1.5, "{:?}", out.report);
    // Every locked vertex is still there, unmoved, with its identity row, and every edge between
    // two locked vertices still exists.
    let mut where_is = vec![None; moved.len()];
    for (r, row) in out.provenance.outer_iterator().enumerate() {
        if row.nnz() == 1 && row.data()[0] == 1.0 {
            where_is[row.indices()[0]] = Some(meshcore::VertexId(r as u32));
        }
    }
    for (i, &l) in locked.iter().enumerate() {
        if l {
            let w = where_is[i].expect("locked vertex lost");
            assert_eq!(out.mesh.position(w), moved[i]);
        }
    }
    for t in &f {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if locked[a] && locked[b] {
                assert!(out
                    .mesh
                    .find_halfedge(where_is[a].unwrap(), where_is[b].unwrap())
                    .is_some());
            }
        }
    }
}

#[test]
fn long_locked_edges_are_left_alone_and_reported() {
    // The first row is locked and its edges are 5 long with eps 1: the faces on them can never
    // be refined, so they and everything they pin are reported instead of split forever.
    let (v, f) = generate::grid(4, 4);
    let stretched: Vec<[f64; 3]> = v.iter().map(|p| [p[0] * 5.0, p[1] * 5.0, 0.0]).collect();
    let mesh = Mesh::from_triangles(stretched.clone(), &f).unwrap();
    let mut params = CorrectionParams::new(1.0);
    params.locked = (0..stretched.len()).map(|i| i < 5).collect();
    let out = correct_topology(&mesh, &params).unwrap();
    out.mesh.validate().unwrap();
    assert_eq!(out.report.locked_long_edges, 4);
    assert!(out.report.pinned_long_edges >= 4);
    assert!(out.report.max_unlocked_edge_out <= 1.0);
}

#[test]
fn invalid_parameters_are_typed_errors() {
    let (v, f) = generate::grid(2, 2);
    let mesh = Mesh::from_triangles(v, &f).unwrap();
    assert!(correct_topology(&mesh, &CorrectionParams::new(0.0)).is_err());
    assert!(correct_topology(&mesh, &CorrectionParams::new(f64::NAN)).is_err());
    let mut p = CorrectionParams::new(1.0);
    p.reference = Some(vec![[0.0; 3]; 2]);
    assert!(correct_topology(&mesh, &p).is_err());
}

#[test]
fn inward_closed_components_are_rewound_and_corners_follow() {
    // An icosphere wound inward next to an outward one: only the inward one is re-wound, and
    // every output corner's provenance names the input corner at the same vertex.
    let (v, f) = generate::icosphere(1);
    let n = v.len() as u32;
    let mut faces: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let mut positions = v.clone();
    positions.extend(v.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
    faces.extend(f.iter().map(|t| t.map(|i| i + n)));
    let mesh = Mesh::from_triangles(positions.clone(), &faces).unwrap();
    let out = correct_topology(&mesh, &CorrectionParams::new(10.0)).unwrap();
    out.mesh.validate().unwrap();
    assert_eq!(out.report.rewound_faces, f.len());
    assert_eq!(out.report.splits, 0);
    let labels = out.mesh.connected_components();
    assert_eq!(labels.count, 2);
    let mut volume = [0.0f64; 2];
    for face in out.mesh.faces() {
        let [a, b, c] = out.mesh.face_vertices(face).map(|x| out.mesh.position(x));
        let cr = [
            b[1] * c[2] - b[2] * c[1],
            b[2] * c[0] - b[0] * c[2],
            b[0] * c[1] - b[1] * c[0],
        ];
        let l = labels.vertex_labels[out.mesh.face_vertices(face)[0].index()] as usize;
        volume[l] += (a[0] * cr[0] + a[1] * cr[1] + a[2] * cr[2]) / 6.0;
    }
    assert!(volume[0] > 0.0 && volume[1] > 0.0, "{volume:?}");
    for (i, face) in out.mesh.faces().enumerate() {
        for (k, vtx) in out.mesh.face_vertices(face).into_iter().enumerate() {
            let row = out.corner_provenance.outer_view(3 * i + k).unwrap();
            assert_eq!(row.nnz(), 1);
            let c = row.indices()[0];
            let input_vertex = faces[c / 3][c % 3];
            let p = out.provenance.outer_view(vtx.index()).unwrap();
            assert_eq!(p.indices(), &[input_vertex as usize]);
            assert_eq!(out.face_provenance[i] as usize, c / 3);
        }
    }
}

#[test]
fn results_are_bit_identical_across_runs_and_thread_counts() {
    // A torus with spikes, with and without a reference: runs on 1 thread and on 4 threads give
    // the same mesh, the same provenance and the same report, bit for bit. The torus is big
    // enough for the parallel passes to split their work (more than 4096 corner rows).
    let (v, f) = generate::torus(48, 40);
    let d = Deformation {
        stretch: [2.5, 1.0, 0.7],
        spikes: vec![
            (3, [4.0, -2.0, 1.0]),
            (11, [-3.0, 0.5, 5.0]),
            (17, [0.0, 6.0, 0.0]),
            (900, [0.0, 3.0, 3.0]),
        ],
    };
    let deformed = deform(&v, &d);
    let mesh = Mesh::from_triangles(deformed, &f).unwrap();
    let pool = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    for reference in [None, Some(v.clone())] {
        let mut params = CorrectionParams::new(0.1);
        params.reference = reference;
        let a = pool(1).install(|| correct_topology(&mesh, &params).unwrap());
        let b = pool(4).install(|| correct_topology(&mesh, &params).unwrap());
        assert!(a.corner_provenance.rows() > 3 * 4096);
        assert_eq!(a.report, b.report);
        assert_eq!(a.mesh.to_triangles().1, b.mesh.to_triangles().1);
        let bits = |m: &Mesh| -> Vec<u64> {
            m.positions()
                .iter()
                .flat_map(|p| p.map(f64::to_bits))
                .collect()
        };
        assert_eq!(bits(&a.mesh), bits(&b.mesh));
        assert_eq!(a.provenance, b.provenance);
        assert_eq!(a.corner_provenance, b.corner_provenance);
        assert_eq!(a.face_provenance, b.face_provenance);
        assert!(a.report.splits > 0);
    }
}

#[test]
fn dragged_vertices_fold_and_are_fixed_or_reported() {
    // A flat 9 x 9 grid (unit cells) with one interior vertex dragged in the plane across its
    // ring by 1.2 to 3.4 cells in 8 directions: against the flat reference its faces fold.
    // Without locks, the correction resolves every fold. With the dragged vertex's ring locked,
    // no flip, collapse or removal may touch the fold: it must stay and be reported (as folds
    // remaining and holes left unfilled), never silently. Every output keeps the invariants and
    // the provenance, and the faces folded against the reference carried through P are exactly
    // the reported ones.
    let (v, f) = generate::grid(9, 9);
    let (mut cases, mut fixed_cases) = (0, 0);
    // Interior vertices (row-major, 10 per row).
    for (vertex, step) in [
        (33usize, 1.2f64),
        (44, 1.6),
        (45, 1.9),
        (54, 2.6),
        (55, 3.4),
    ] {
        for dir in 0..8 {
            let a = dir as f64 * std::f64::consts::TAU / 8.0;
            let mut moved = v.clone();
            moved[vertex][0] += step * a.cos();
            moved[vertex][1] += step * a.sin();
            let mesh = Mesh::from_triangles(moved.clone(), &f).unwrap();
            let ring: Vec<usize> = mesh
                .vertex_neighbors(meshcore::VertexId(vertex as u32))
                .map(|w| w.index())
                .collect();
            for (max_edge, lock_ring) in [(0.9, false), (4.0, false), (0.9, true), (4.0, true)] {
                let mut params = CorrectionParams::new(max_edge);
                params.reference = Some(v.clone());
                if lock_ring {
                    params.locked = vec![false; v.len()];
                    for &w in &ring {
                        params.locked[w] = true;
                    }
                }
                let out = correct_topology(&mesh, &params).unwrap();
                let case = format!(
                    "vertex {vertex} step {step} dir {dir} eps {max_edge} locked {lock_ring}: {:?}",
                    out.report
                );
                check_output_invariants(&mesh, &out, &params).unwrap();
                check_provenance(&moved, &out).unwrap();
                // The reference positions of the output vertices: P times the input reference.
                let reference: Vec<[f64; 3]> = out
                    .provenance
                    .outer_iterator()
                    .map(|row| {
                        let mut q = [0.0; 3];
                        for (c, w) in row.iter() {
                            for k in 0..3 {
                                q[k] += w * v[c][k];
                            }
                        }
                        q
                    })
                    .collect();
                let normal_z = |p: [[f64; 3]; 3]| {
                    (p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                        - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])
                };
                let folded = out
                    .mesh
                    .faces()
                    .filter(|&g| {
                        let vs = out.mesh.face_vertices(g);
                        let now = normal_z(vs.map(|x| out.mesh.position(x)));
                        let then = normal_z(vs.map(|x| reference[x.index()]));
                        now * then < 0.0
                    })
                    .count();
                assert_eq!(folded, out.report.folds_remaining, "{case}");
                let input_folds = f
                    .iter()
                    .filter(|t| {
                        normal_z(t.map(|i| moved[i as usize])) * normal_z(t.map(|i| v[i as usize]))
                            < 0.0
                    })
                    .count();
                if lock_ring && input_folds > 0 {
                    assert!(folded > 0 && out.report.holes_unfilled > 0, "{case}");
                } else {
                    assert_eq!(folded, 0, "{case}");
                }
                if !lock_ring && input_folds > 0 {
                    fixed_cases += 1;
                }
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 160);
    // Most drags fold something (all but the short diagonal ones).
    assert!(fixed_cases >= 60, "{fixed_cases}");
}

#[test]
fn spiked_meshes_without_a_reference_end_with_no_tiny_face() {
    // Shrunk cases of the property test above (folds are judged against the neighbours here).
    // Guards against repairs taking turns without end: an in-face flip making a fold the fold
    // repair flips back, or a fold repair making an edge longer than eps whose split folds a
    // face again, each turn halving an edge until tiny faces are left when the rounds run out.
    let cases = [
        (
            generate::torus(4, 6),
            [2.0593598429623023, 2.1226855739568022, 2.579777564257337],
            vec![
                (23, [0.0, -4.525102646424975, 0.0]),
                (
                    23,
                    [
                        5.480165321994372,
                        -0.20398115403914405,
                        -0.15382526538192465,
                    ],
                ),
                (12, [0.0, 0.0, 4.893046626067893]),
            ],
            0.562422162935279,
        ),
        (
            generate::torus(3, 6),
            [0.5668533701664469, 1.3199192485140716, 1.1117660876725297],
            vec![
                (
                    2,
                    [0.07485383468931606, 0.7309309115578253, -1.3590904049211736],
                ),
                (4, [4.765407482436499, 0.0, 5.986979061843008]),
                (
                    8,
                    [-5.940750004073709, -2.084609196632881, -5.05274291383995],
                ),
            ],
            1.1833035767997913,
        ),
        (
            generate::torus(3, 6),
            [0.5668533701664469, 1.3199192485140716, 1.1117660876725297],
            vec![
                (
                    983623520,
                    [0.07485383468931606, 0.7309309115578253, -1.3590904049211736],
                ),
                (4036374670, [0.0, -3.657748422410978, 5.986979061843008]),
            ],
            1.1833035767997913,
        ),
        (
            generate::grid(6, 6),
            [2.285482174107076, 1.5417465278429738, 0.5],
            vec![
                (
                    2413739651,
                    [-5.576339419141357, 4.957472628631649, 0.6684138713362704],
                ),
                (417289678, [-3.246721393007435, -5.54016465083513, 0.0]),
            ],
            0.5,
        ),
    ];
    for (tris, stretch, spikes, eps) in cases {
        let d = Deformation { stretch, spikes };
        let deformed = deform(&tris.0, &d);
        let mesh = Mesh::from_triangles(deformed.clone(), &tris.1).unwrap();
        let params = CorrectionParams::new(eps);
        let out = correct_topology(&mesh, &params).unwrap();
        assert_eq!(out.report.tiny_faces_remaining, 0, "{:?}", out.report);
        check_output_invariants(&mesh, &out, &params).unwrap();
        assert_eq!(out.mesh.euler_characteristic(), mesh.euler_characteristic());
        check_provenance(&deformed, &out).unwrap();
    }
}

#[test]
fn noisy_offsets_are_repaired_once_before_the_splits() {
    // What a network predicts early in training: every vertex offset by noise of one to four
    // mean edges, on a surface stretched so most edges need splits. A folded face split first
    // became a fold in every sub-face, each repaired on its own, and every collapse lengthened
    // edges the next split pass cut again: 6 to 240 repairs per folded input face, folds left.
    let (v, f) = generate::icosphere(3);
    let mesh = Mesh::from_triangles(v.clone(), &f).unwrap();
    let h = mesh.edges().map(|e| mesh.edge_length(e)).sum::<f64>() / mesh.n_edges() as f64;
    let mut uniform = meshlam_tests::uniform_noise(0x2545_f491_4f6c_dd1d);
    // Repairs per folded input face allowed: at four mean edges almost half the faces fold.
    for (amplitude, repairs_per_fold) in [(1.0, 2), (2.0, 2), (4.0, 10)] {
        let deformed: Vec<[f64; 3]> = v
            .iter()
            .map(|p| [0, 1, 2].map(|k| 1.5 * p[k] + amplitude * h * uniform()))
            .collect();
        let normal = |p: &[[f64; 3]], t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| p[i as usize]);
            let (u, w) = (
                [0, 1, 2].map(|k| b[k] - a[k]),
                [0, 1, 2].map(|k| c[k] - a[k]),
            );
            [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ]
        };
        let folded_in = f
            .iter()
            .filter(|t| {
                let (n, r) = (normal(&deformed, t), normal(&v, t));
                n[0] * r[0] + n[1] * r[1] + n[2] * r[2] < 0.0
            })
            .count();
        let mesh = Mesh::from_triangles(deformed.clone(), &f).unwrap();
        let mut params = CorrectionParams::new(0.5 * h);
        params.reference = Some(v.clone());
        let out = correct_topology(&mesh, &params).unwrap();
        let r = &out.report;
        let case = format!("amplitude {amplitude}, {folded_in} folded input faces: {r:?}");
        check_output_invariants(&mesh, &out, &params).unwrap();
        check_provenance(&deformed, &out).unwrap();
        assert!(folded_in > 100, "{case}");
        assert_eq!(r.folds_remaining, 0, "{case}");
        assert!(
            r.folds_fixed_by_flip + r.folds_fixed_by_collapse <= repairs_per_fold * folded_in,
            "{case}"
        );
    }
}
