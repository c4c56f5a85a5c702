//! Rebuilding a compact mesh from a new face list while carrying every attribute: vertex slots
//! are kept (so vertex attributes and provenance are unchanged), each new face names the old
//! face its face attributes come from and, per corner, the old corner (halfedge) its corner
//! attributes come from. Used by the operations the local edits cannot express: re-winding a
//! component and filling a hole.

use crate::build::BuildError;
use crate::handles::FaceId;
use crate::mesh::Mesh;

/// A face of the rebuilt mesh.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NewFace {
    /// Its vertices (vertex slots of the old mesh), in winding order.
    pub verts: [u32; 3],
    /// The old face whose face attributes it takes.
    pub src: u32,
    /// Per entry of `verts`: the old halfedge whose corner attributes it takes.
    pub corners: [u32; 3],
}

/// The rebuilt mesh and where its faces and corners came from.
pub(crate) struct Rebuilt {
    pub mesh: Mesh,
    /// Per new halfedge: the old halfedge its corner came from (`u32::MAX` for boundary
    /// halfedges without an old boundary counterpart).
    pub corner_src: Vec<u32>,
}

/// Builds the mesh of `faces` over the vertex slots of `old` (which must be compact).
pub(crate) fn rebuild(old: &Mesh, faces: &[NewFace]) -> Result<Rebuilt, BuildError> {
    debug_assert!(!old.has_garbage());
    let tris: Vec<[u32; 3]> = faces.iter().map(|f| f.verts).collect();
    let mut mesh = Mesh::from_triangles(old.positions.clone(), &tris)?;
    mesh.vertex_attrs = old.vertex_attrs.clone();
    let face_src: Vec<u32> = faces.iter().map(|f| f.src).collect();
    let mut fa = old.face_attrs.clone();
    fa.gather(&face_src);
    mesh.face_attrs = fa;
    let mut corner_src = vec![u32::MAX; mesh.halfedge_capacity()];
    for (i, nf) in faces.iter().enumerate() {
        for h in mesh.face_corners(FaceId(i as u32)) {
            let v = mesh.to_vertex(h).0;
            if let Some(k) = nf.verts.iter().position(|&x| x == v) {
                corner_src[h.index()] = nf.corners[k];
            }
        }
    }
    for h in mesh.halfedges() {
        if mesh.is_boundary_halfedge(h)
            && let Some(k) = old.find_halfedge(mesh.from_vertex(h), mesh.to_vertex(h))
        {
            corner_src[h.index()] = k.0;
        }
    }
    if old.halfedge_capacity() > 0 {
        // Slots without a source (no corner there) take halfedge 0's values; they are never
        // read as corners.
        let gather: Vec<u32> = corner_src
            .iter()
            .map(|&c| if c == u32::MAX { 0 } else { c })
            .collect();
        let mut ca = old.corner_attrs.clone();
        ca.gather(&gather);
        mesh.corner_attrs = ca;
    }
    Ok(Rebuilt { mesh, corner_src })
}
