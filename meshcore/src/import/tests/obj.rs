//! The OBJ reader and writer: parsing, errors, round trips with UVs, repairs through OBJ.

use super::*;
use crate::handles::FaceId;
use crate::mesh::Mesh;

#[test]
fn obj_polygons_fan_triangulate_and_relative_indices_resolve() {
    let d = parse_obj(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nf 1 2 3 4 5\nf -1 -2 -3\n")
        .unwrap();
    assert_eq!(d.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [4, 3, 2]]);
    assert_eq!(d.face_lines, vec![6, 6, 6, 7]);
}

#[test]
fn obj_bad_indices_reach_the_defect_report() {
    let d = parse_obj(b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 0 1 2\nf 1 2 9\nf 1 2 3\n").unwrap();
    assert_eq!(d.faces, vec![[-1, 0, 1], [0, 1, 8], [0, 1, 2]]);
    let r = inspect(&d.positions, &d.faces, &opts()).unwrap();
    assert_eq!(r.out_of_range_indices.len(), 2);
    assert_eq!(r.nonfinite_vertices, vec![2]);
}

#[test]
fn obj_parse_errors_name_the_line() {
    for (text, line) in [
        (&b"v 0 0 0\nv 1 x 0\n"[..], 2),
        (b"v 0 0\n", 1),
        (b"v 0 0 0\nv 1 0 0\nf 1 2\n", 3),
        (b"v 0 0 0\nf 1/2/3/4 1 1\n", 2),
        (b"\xff\n", 1),
        (b"v 0 0 0\nvt 0 0\nf 1/1 1/1 1/1\nf 1 1 1\n", 4),
        (b"v 0 0 0\nf 1/a 1 1\n", 2),
    ] {
        let e = parse_obj(text).unwrap_err();
        let l = match e {
            ObjError::Parse { line, .. } | ObjError::MixedTexcoords { line } => line,
            ObjError::Io { .. } => unreachable!(),
        };
        assert_eq!(l, line, "{}", String::from_utf8_lossy(text));
    }
}

#[test]
fn obj_texcoord_indices_out_of_range_are_an_error() {
    let d = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/2\n").unwrap();
    let e = obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap_err();
    assert!(matches!(
        e,
        ImportError::TexcoordOutOfRange {
            face: 0,
            corner: 2,
            value: 1,
            n_texcoords: 1
        }
    ));
}

fn corner_uvs(m: &Mesh) -> Vec<[[u64; 2]; 3]> {
    let uv = m.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    m.faces()
        .map(|f| m.face_corners(f).map(|h| uv[h.index()].map(f64::to_bits)))
        .collect()
}

#[test]
fn obj_round_trip_is_lossless_with_seams_and_awkward_floats() {
    // A quad whose diagonal is a UV seam: 4 vertices, 6 texture coordinates.
    let text =
        b"v 0.1 -0.0 1e-310\nv 1.2345678901234567e29 0.30000000000000004 -2.5\nv 3.141592653589793 1 0\nv 0 1 7\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0.25 0.5\nvt 0.75 0.5\nvt 0.1 0.9\nf 1/1 2/2 3/3\nf 1/4 3/5 4/6\n";
    let d = parse_obj(text).unwrap();
    // Face 0 is 1e29 long and about 3 wide: flat by the default test, kept by an absolute one.
    let exact = ImportOptions {
        area_tolerance: crate::degeneracy::AreaTolerance::Absolute(0.0),
    };
    let m = obj_to_mesh(&d, ImportMode::Strict, &exact).unwrap().mesh;
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let d2 = parse_obj(&out).unwrap();
    assert_eq!(
        d2.positions
            .iter()
            .map(|p| p.map(f64::to_bits))
            .collect::<Vec<_>>(),
        d.positions
            .iter()
            .map(|p| p.map(f64::to_bits))
            .collect::<Vec<_>>()
    );
    assert_eq!(d2.faces, d.faces);
    assert_eq!(d2.texcoords.len(), 6);
    let m2 = obj_to_mesh(&d2, ImportMode::Strict, &exact).unwrap().mesh;
    assert_eq!(corner_uvs(&m2), corner_uvs(&m));
    // Writing again gives the same bytes.
    let mut out2 = Vec::new();
    write_obj(&m2, &mut out2).unwrap();
    assert_eq!(out, out2);
}

#[test]
fn obj_repair_carries_uvs_through_flips() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nf 1/1 2/2 3/3\nf 2/2 3/3 4/4\n";
    let d = parse_obj(text).unwrap();
    let r = obj_to_mesh(&d, ImportMode::Repair, &opts()).unwrap();
    assert_eq!(r.report.flipped_faces, vec![1]);
    let uv = r.mesh.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    // Every corner's UV equals the texture coordinate of its vertex (this file has no seams).
    for f in r.mesh.faces() {
        for (h, v) in r
            .mesh
            .face_corners(f)
            .into_iter()
            .zip(r.mesh.face_vertices(f))
        {
            assert_eq!(uv[h.index()], d.texcoords[v.index()]);
        }
    }
}

/// The FLAME template, read from the path in `FLAME_TEMPLATE_OBJ` (licensed data, never
/// copied); run with `--ignored`, and fails without the variable.
#[test]
#[ignore = "needs FLAME_TEMPLATE_OBJ (the licensed FLAME template)"]
fn flame_template_keeps_every_seam_and_round_trips() {
    let path = std::env::var("FLAME_TEMPLATE_OBJ")
        .expect("FLAME_TEMPLATE_OBJ must name the FLAME template OBJ");
    let d = read_obj(&path).unwrap();
    let tf = d.texcoord_faces.clone().unwrap();
    assert_eq!(
        (d.positions.len(), d.texcoords.len(), d.faces.len()),
        (5023, 5118, 9976)
    );
    // The counts libigl and pymeshlab give for the template: 14995 edges, 3 components,
    // 2 boundary loops, Euler characteristic 4.
    let r = inspect(&d.positions, &d.faces, &opts()).unwrap();
    assert!(r.is_clean(), "{r}");
    assert_eq!(
        (
            r.edges,
            r.components,
            r.boundary_loops,
            r.euler_characteristic
        ),
        (14995, 3, 2, 4)
    );
    let m = obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap().mesh;
    let mut file_pairs: Vec<(i64, i64)> = d
        .faces
        .iter()
        .zip(&tf)
        .flat_map(|(v, t)| (0..3).map(move |k| (v[k], t[k])))
        .collect();
    file_pairs.sort_unstable();
    file_pairs.dedup();
    let uv = m.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    let mut mesh_pairs: Vec<(usize, [u64; 2])> = m
        .faces()
        .flat_map(|f| {
            m.face_corners(f)
                .into_iter()
                .zip(m.face_vertices(f))
                .collect::<Vec<_>>()
        })
        .map(|(h, v)| (v.index(), uv[h.index()].map(f64::to_bits)))
        .collect();
    mesh_pairs.sort_unstable();
    mesh_pairs.dedup();
    assert_eq!(mesh_pairs.len(), file_pairs.len());
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let d2 = parse_obj(&out).unwrap();
    assert_eq!(d2.faces, d.faces);
    assert!(d2
        .positions
        .iter()
        .zip(&d.positions)
        .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    let m2 = obj_to_mesh(&d2, ImportMode::Strict, &opts()).unwrap().mesh;
    assert_eq!(corner_uvs(&m2), corner_uvs(&m));
}

#[test]
fn obj_writer_skips_deleted_elements_and_keeps_edited_uvs() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0.5\n\
f 1/1 2/2 3/3\nf 3/3 2/2 4/4\nf 2/5 5/5 4/5\n";
    let d = parse_obj(text).unwrap();
    let mut m = obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap().mesh;
    let e = m
        .find_halfedge(crate::VertexId(1), crate::VertexId(2))
        .unwrap()
        .edge();
    m.split_edge(e, 0.25).unwrap();
    m.delete_face(FaceId(2)).unwrap();
    m.validate().unwrap();
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let d2 = parse_obj(&out).unwrap();
    assert_eq!(
        (d2.positions.len(), d2.faces.len()),
        (m.n_vertices(), m.n_faces())
    );
    // Vertex 4 lost its only face but is still live: written, and unreferenced on re-import.
    let r2 = obj_to_mesh(&d2, ImportMode::Repair, &opts()).unwrap();
    assert_eq!(r2.report.dropped_vertices, vec![4]);
    assert!(r2.report.flipped_faces.is_empty() && r2.report.dropped_faces.is_empty());
    assert_eq!(corner_uvs(&r2.mesh), corner_uvs(&m));
}

#[test]
fn obj_lines_may_end_in_lf_crlf_or_a_lone_cr_and_errors_count_them_alike() {
    let body = [
        "v 0 0 0",
        "v 1 0 0",
        "v 0 1 0",
        "vt 0 0",
        "vt 1 0",
        "vt 0 1",
        "f 1/1 2/2 3/3",
    ];
    for end in ["\n", "\r\n", "\r"] {
        let text = body.join(end) + end;
        let d = parse_obj(text.as_bytes()).unwrap();
        assert_eq!(d.positions.len(), 3, "{end:?}");
        assert_eq!(d.faces, vec![[0, 1, 2]]);
        assert_eq!(d.texcoord_faces, Some(vec![[0, 1, 2]]));
        assert_eq!(d.face_lines, vec![7]);
        // A bad line is reported by the same number whatever the line ends.
        let bad = format!("{}{end}v 1 x 0{end}", body[..3].join(end));
        let e = parse_obj(bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 4"), "{end:?}: {e}");
    }
}

#[test]
fn faces_on_a_non_finite_texture_coordinate_are_dropped_or_refused() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt nan 0\nvt 1 0\nvt 0 1\nvt 1 inf\n\
f 1/3 2/2 3/3\nf 2/2 4/4 3/3\nf 1/1 3/3 2/2\n";
    let d = parse_obj(text).unwrap();
    // Face 2 repeats face 0's vertices reversed: a conflict either way; its NaN corner drops it.
    let r = obj_to_mesh(&d, ImportMode::Repair, &opts()).unwrap();
    assert_eq!(
        drop_reasons(&r.report),
        vec![
            (
                1,
                DropReason::NonFiniteTexcoord {
                    corner: 1,
                    texcoord: 3
                }
            ),
            (
                2,
                DropReason::NonFiniteTexcoord {
                    corner: 0,
                    texcoord: 0
                }
            ),
        ]
    );
    assert_eq!(r.mesh.n_faces(), 1);
    let uv = r.mesh.corner_attributes().get::<[f64; 2]>("uv").unwrap();
    assert!(uv.iter().flatten().all(|x| x.is_finite()));
    assert!(matches!(
        obj_to_mesh(&d, ImportMode::Strict, &opts()).unwrap_err(),
        ImportError::TexcoordNonFinite {
            face: 1,
            corner: 1,
            texcoord: 3
        }
    ));
}
