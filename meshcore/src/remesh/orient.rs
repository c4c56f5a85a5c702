//! Outward orientation: a closed connected component whose signed volume is negative is wound
//! inward. A [`Mesh`](crate::Mesh) is consistently oriented per component by construction, so
//! re-winding all faces of such a component makes it outward.

use crate::mesh::Mesh;
use crate::vector::{cross, dot};

/// Per face slot: whether the face belongs to a closed component with negative signed volume
/// (deleted faces: `false`); `None` when no face does (the usual case, found without building
/// the per-face list).
pub(crate) fn inward_faces(mesh: &Mesh) -> Option<Vec<bool>> {
    // Components by a flood fill over the faces across their edges: in a mesh every vertex has
    // one fan, so these are the vertex-connected components (without the isolated vertices).
    let mut label = vec![u32::MAX; mesh.face_capacity()];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for f in mesh.faces() {
        if label[f.index()] != u32::MAX {
            continue;
        }
        label[f.index()] = count;
        stack.push(f);
        while let Some(g) = stack.pop() {
            for h in mesh.face_corners(g) {
                if let Some(k) = mesh.face(h.twin())
                    && label[k.index()] == u32::MAX
                {
                    label[k.index()] = count;
                    stack.push(k);
                }
            }
        }
        count += 1;
    }
    // Closed: no edge of the component has a side without a face. The volumes are summed in
    // face order.
    let mut closed = vec![true; count as usize];
    let mut volume = vec![0.0f64; count as usize];
    for f in mesh.faces() {
        let c = label[f.index()] as usize;
        let hs = mesh.face_corners(f);
        if hs.iter().any(|h| mesh.is_boundary_halfedge(h.twin())) {
            closed[c] = false;
        }
        let [a, b, d] = mesh.face_vertices(f).map(|v| mesh.position(v));
        volume[c] += dot(a, cross(b, d)) / 6.0;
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
        out[f.index()] = inward[label[f.index()] as usize];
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
        let inward = Mesh::from_triangles(v.clone(), &rev).unwrap();
        assert!(inward_faces(&inward).unwrap().iter().all(|&x| x));
        // Two closed components, the second inward: only its faces.
        let n = v.len() as u32;
        let mut both_v = v.clone();
        both_v.extend(v.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
        let mut both_f = f.clone();
        both_f.extend(f.iter().map(|t| [t[0] + n, t[2] + n, t[1] + n]));
        let flags = inward_faces(&Mesh::from_triangles(both_v, &both_f).unwrap()).unwrap();
        assert!(flags[..f.len()].iter().all(|&x| !x));
        assert!(flags[f.len()..].iter().all(|&x| x));
        // An open grid is never re-wound, whatever its orientation.
        let (v, f) = generate::grid(3, 3);
        let rev: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(inward_faces(&Mesh::from_triangles(v, &rev).unwrap()).is_none());
    }
}
