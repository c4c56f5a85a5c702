//! Outward orientation: a closed connected component whose signed volume is negative is wound
//! inward. A [`Mesh`](crate::Mesh) is consistently oriented per component by construction, so
//! re-winding all faces of such a component makes it outward.

use crate::mesh::Mesh;
use crate::ops::geometry::{cross, dot};

/// Per face slot: whether the face belongs to a closed component with negative signed volume
/// (deleted faces: `false`); `None` when no face does (the usual case, found without building
/// the per-face list).
pub(crate) fn inward_faces(mesh: &Mesh) -> Option<Vec<bool>> {
    let comps = mesh.connected_components();
    let mut closed = vec![true; comps.count];
    for h in mesh.halfedges() {
        if mesh.is_boundary_halfedge(h) {
            closed[comps.vertex_labels[mesh.to_vertex(h).index()] as usize] = false;
        }
    }
    let mut volume = vec![0.0f64; comps.count];
    for f in mesh.faces() {
        let vs = mesh.face_vertices(f);
        let [a, b, c] = vs.map(|v| mesh.position(v));
        volume[comps.vertex_labels[vs[0].index()] as usize] += dot(a, cross(b, c)) / 6.0;
    }
    let inward: Vec<bool> = closed
        .iter()
        .zip(&volume)
        .map(|(&closed, &vol)| closed && vol < 0.0)
        .collect();
    if !inward.contains(&true) {
        return None;
    }
    let mut out = vec![false; mesh.face_capacity()];
    for f in mesh.faces() {
        let label = comps.vertex_labels[mesh.face_vertices(f)[0].index()] as usize;
        out[f.index()] = inward[label];
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate;

    #[test]
    fn an_inward_sphere_is_found_and_an_outward_one_is_not() {
        let (v, f) = generate::icosphere(1);
        let out = Mesh::from_triangles(v.clone(), &f).unwrap();
        assert!(inward_faces(&out).is_none());
        let rev: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let inward = Mesh::from_triangles(v, &rev).unwrap();
        assert!(inward_faces(&inward).unwrap().iter().all(|&x| x));
        // An open grid is never re-wound, whatever its orientation.
        let (v, f) = generate::grid(3, 3);
        let rev: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(inward_faces(&Mesh::from_triangles(v, &rev).unwrap()).is_none());
    }
}
