//! Closest points of a mesh to query points (`Q x 3`, any float or integer dtype), packed as
//! `meshlam closest` writes them: `face` (`Q`, int64), `barycentric` (`Q x 3`), `point` (`Q x 3`)
//! and `sqr_distance` (`Q`), all float64.
//!
//! ```no_run
//! use std::path::Path;
//! let s = netbridge::pipeline::closest_file(
//!     Path::new("head.obj"), Path::new("points.npy"), Path::new("closest.npz"),
//! ).unwrap();
//! println!("{} queries", s.queries);
//! ```

use super::mesh_input::load_triangles;
use super::Error;
use crate::tensor::{read_tensors, write_npz, Array, Compression, Tensors};
use meshcore::spatial::FaceBvh;
use std::path::Path;

/// Builds the BVH, runs the queries and packs the results; errors are prefixed by the mesh's
/// and the points' names.
pub(crate) fn closest_named(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    points: &[[f64; 3]],
    [mesh, queries]: [&str; 2],
) -> Result<Tensors, Error> {
    let bvh = FaceBvh::new(positions, faces).map_err(super::within(mesh))?;
    let res = bvh.closest_points(points).map_err(super::within(queries))?;
    let q = res.len();
    let arr = |shape: &[usize], v: Vec<f64>| Array::from_vec(shape, v).map_err(Error::from);
    let mut z = Tensors::new("closest.npz");
    z.insert(
        "face",
        Array::from_vec(
            &[q],
            res.iter().map(|c| c.face as i64).collect::<Vec<i64>>(),
        )
        .map_err(Error::from)?,
    );
    z.insert(
        "barycentric",
        arr(&[q, 3], res.iter().flat_map(|c| c.barycentric).collect())?,
    );
    z.insert(
        "point",
        arr(&[q, 3], res.iter().flat_map(|c| c.point).collect())?,
    );
    z.insert(
        "sqr_distance",
        arr(&[q], res.iter().map(|c| c.sqr_distance).collect())?,
    );
    Ok(z)
}

/// Reads `Q x 3` points (any numeric dtype) from a tensor file (key `points` where it holds
/// several).
pub fn read_points(path: &std::path::Path) -> Result<Vec<[f64; 3]>, Error> {
    let t = read_tensors(path)?;
    let (_, p) = t.pick(&["points"])?;
    if p.shape().len() != 2 || p.shape()[1] != 3 {
        return Err(Error::Input(format!(
            "{}: expected shape (Q, 3), got {:?}",
            path.display(),
            p.shape()
        )));
    }
    let flat = p.to_f64_vec()?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Closest points of the mesh file `mesh` to the points of the tensor file `points`, written to
/// `out` (see the module docs); returns the summary (`queries`, `faces`).
pub fn closest_file(mesh: &Path, points: &Path, out: &Path) -> Result<ClosestSummary, Error> {
    let (v, f) = load_triangles(mesh)?;
    let queries = read_points(points)?;
    let names = [mesh.display(), points.display()].map(|n| n.to_string());
    let z = closest_named(&v, &f, &queries, [&names[0], &names[1]])?;
    write_npz(out, &z, Compression::Stored)?;
    Ok(ClosestSummary {
        queries: queries.len(),
        faces: f.len(),
    })
}

/// What `meshlam closest` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ClosestSummary {
    /// Query points.
    pub queries: usize,
    /// Faces of the mesh.
    pub faces: usize,
}

/// Deterministic query points in the bounding box of `v` padded by 10%.
///
/// ```
/// let q = netbridge::pipeline::bench_points(&[[0.0; 3], [1.0; 3]], 5);
/// assert_eq!(q.len(), 5);
/// assert!(q.iter().flatten().all(|&x| (-0.11..1.11).contains(&x)));
/// ```
pub fn bench_points(v: &[[f64; 3]], n: usize) -> Vec<[f64; 3]> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let mut stream = meshcore::random::SplitMix64::new(0x9E37_79B9_7F4A_7C15);
    let mut next = || stream.uniform();
    (0..n)
        .map(|_| {
            [0, 1, 2].map(|d| {
                let pad = 0.1 * (hi[d] - lo[d]);
                lo[d] - pad + (hi[d] - lo[d] + 2.0 * pad) * next()
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_above_a_triangle_is_at_its_height_squared() {
        let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let z = closest_named(&v, &[[0, 1, 2]], &[[0.0, 0.0, 2.0]], ["m", "q"]).unwrap();
        let d = z.get("sqr_distance").unwrap().to_f64_vec().unwrap();
        assert_eq!(d, vec![4.0]);
        let e = closest_named(&v, &[], &[[0.0; 3]], ["m", "q"]).unwrap_err();
        assert!(e.to_string().starts_with("m: "), "{e}");
    }
}
