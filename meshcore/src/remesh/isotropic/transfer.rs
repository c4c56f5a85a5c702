//! Carrying the input's attributes to the output.
//!
//! - Vertex attributes: output vertex `i` gets the combination of the input vertices in row `i`
//!   of the provenance matrix, by each column's rule (`Interpolate`: the barycentric
//!   interpolation; `Copy`: the value of the heaviest input vertex; `Default`: the default).
//! - Face attributes: copied from the input face under the output face's centroid.
//! - Corner attributes (UVs): every corner of an output face is read from the input *chart* of
//!   that face's source face (the input faces connected across edges whose corner values agree
//!   on both sides, so a UV seam separates charts). A corner whose vertex lies on an input face
//!   of the same chart takes that face's corners with the vertex's barycentric weights (exact
//!   within a chart); otherwise (its vertex is across a seam) it takes the source face's corners
//!   at the closest point of the source face, so a face straddling a seam never mixes the two
//!   sides' values. Columns of types other than `f64`, `f32` and their 2- and 3-arrays never
//!   make seams.

use super::surface::{Location, Surface};
use crate::attributes::Attributes;
use crate::handles::{FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::spatial::closest_point_on_triangle;

fn has_columns(a: &Attributes) -> bool {
    a.names().next().is_some()
}

/// Output vertex attributes from the input's, through the provenance rows.
pub(crate) fn vertex_attributes(mut input: Attributes, rows: &[Vec<(u32, f64)>]) -> Attributes {
    if !has_columns(&input) {
        return Attributes::with_len(rows.len());
    }
    let base = input.len();
    let mut sources = Vec::with_capacity(3);
    for r in rows {
        sources.clear();
        sources.extend(r.iter().map(|&(v, w)| (v as usize, w)));
        input.push_from(&sources);
    }
    let keep: Vec<u32> = (base..base + rows.len()).map(|i| i as u32).collect();
    input.gather(&keep);
    input
}

/// Output face attributes copied from the source faces.
pub(crate) fn face_attributes(mut input: Attributes, source: &[u32]) -> Attributes {
    if !has_columns(&input) {
        return Attributes::with_len(source.len());
    }
    let base = input.len();
    for &f in source {
        input.push_from(&[(f as usize, 1.0)]);
    }
    let keep: Vec<u32> = (base..base + source.len()).map(|i| i as u32).collect();
    input.gather(&keep);
    input
}

fn mark_seams<T: PartialEq>(col: &[T], pairs: &[[usize; 4]], seam: &mut [bool]) {
    for (s, p) in seam.iter_mut().zip(pairs) {
        if col[p[0]] != col[p[1]] || col[p[2]] != col[p[3]] {
            *s = true;
        }
    }
}

/// Chart label per input face: faces joined across interior edges without a seam.
fn charts(input: &Mesh, corners: &Attributes) -> Vec<u32> {
    // Per interior edge: (corner of f at b, corner of g at b, corner of f at a, corner of g at a).
    let mut pairs = Vec::new();
    let mut faces = Vec::new();
    for e in input.edges() {
        let h = e.halfedge(0);
        let o = h.twin();
        if let (Some(f), Some(g)) = (input.face(h), input.face(o)) {
            pairs.push([
                h.index(),
                input.prev(o).index(),
                input.prev(h).index(),
                o.index(),
            ]);
            faces.push((f, g));
        }
    }
    let mut seam = vec![false; pairs.len()];
    let names: Vec<String> = corners.names().map(str::to_string).collect();
    for name in &names {
        macro_rules! try_types {
            ($($t:ty),*) => {
                $(if let Ok(c) = corners.get::<$t>(name) {
                    mark_seams(c, &pairs, &mut seam);
                    continue;
                })*
            };
        }
        try_types!([f64; 2], [f32; 2], [f64; 3], [f32; 3], f64, f32);
    }
    let mut parent: Vec<u32> = (0..input.face_capacity() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    for ((f, g), s) in faces.iter().zip(&seam) {
        if !s {
            let (a, b) = (root(&mut parent, f.0), root(&mut parent, g.0));
            // Smaller root wins, so labels do not depend on anything but the mesh.
            if a < b {
                parent[b as usize] = a;
            } else {
                parent[a as usize] = b;
            }
        }
    }
    (0..input.face_capacity() as u32)
        .map(|f| root(&mut parent, f))
        .collect()
}

/// Output corner attributes (see the module docs). `loc` is per output vertex, `source` per
/// output face.
pub(crate) fn corner_attributes(
    mut input_corners: Attributes,
    input: &Mesh,
    surf: &Surface,
    out: &Mesh,
    loc: &[Location],
    source: &[u32],
) -> Attributes {
    if !has_columns(&input_corners) {
        return Attributes::with_len(out.halfedge_capacity());
    }
    let chart = charts(input, &input_corners);
    let base = input_corners.len();
    let mut sources: Vec<(usize, f64)> = Vec::with_capacity(3);
    // The input corner of face `g` at vertex `u`.
    let corner_at = |g: u32, u: u32| input.corner(FaceId(g), VertexId(u));
    let clamped = |g: u32, p: [f64; 3], sources: &mut Vec<(usize, f64)>| {
        let tri = surf.faces[g as usize].map(|v| surf.positions[v as usize]);
        let (w, _) = closest_point_on_triangle(p, &tri);
        for (h, w) in input.face_corners(FaceId(g)).into_iter().zip(w) {
            sources.push((h.index(), w));
        }
    };
    for i in 0..out.halfedge_capacity() {
        let h = HalfedgeId(i as u32);
        let Some(f) = out.face(h) else {
            input_corners.push_default();
            continue;
        };
        let g = source[f.index()];
        let v = out.to_vertex(h);
        sources.clear();
        let c = chart[g as usize];
        match loc[v.index()] {
            Location::Face(k, w) if chart[k as usize] == c => {
                for (hk, w) in input.face_corners(FaceId(k)).into_iter().zip(w) {
                    sources.push((hk.index(), w));
                }
            }
            Location::Vertex(u) => {
                let found = corner_at(g, u).or_else(|| {
                    input
                        .vertex_faces(VertexId(u))
                        .find(|k| chart[k.index()] == c)
                        .and_then(|k| corner_at(k.0, u))
                });
                match found {
                    Some(hk) => sources.push((hk.index(), 1.0)),
                    None => clamped(g, out.position(v), &mut sources),
                }
            }
            Location::Segment(s, t) => {
                let [a, b] = surf.chains.seg[s as usize];
                let face = input.find_halfedge(VertexId(a), VertexId(b)).and_then(|e| {
                    [e, e.twin()]
                        .into_iter()
                        .filter_map(|k| input.face(k))
                        .find(|k| chart[k.index()] == c)
                });
                match face.and_then(|k| Some((corner_at(k.0, a)?, corner_at(k.0, b)?))) {
                    Some((ca, cb)) => {
                        sources.push((ca.index(), 1.0 - t));
                        sources.push((cb.index(), t));
                    }
                    None => clamped(g, out.position(v), &mut sources),
                }
            }
            Location::Face(..) => clamped(g, out.position(v), &mut sources),
        }
        sources.retain(|&(_, w)| w != 0.0);
        if sources.is_empty() {
            input_corners.push_default();
        } else {
            input_corners.push_from(&sources);
        }
    }
    let keep: Vec<u32> = (base..base + out.halfedge_capacity())
        .map(|i| i as u32)
        .collect();
    input_corners.gather(&keep);
    input_corners
}
