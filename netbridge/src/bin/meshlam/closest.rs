//! `meshlam closest MESH --points P.npy --out RESULT.npz`: closest points of the mesh (OBJ) to
//! each query point (`P.npy`: `Q x 3`, any float or integer dtype). `RESULT.npz` holds `face`
//! (`Q`, int64), `barycentric` (`Q x 3`), `point` (`Q x 3`) and `sqr_distance` (`Q`), all
//! float64; a one-line JSON summary is printed. Also home of `meshlam bench closest`.
//!
//! ```no_run
//! let (v, f) = netbridge::cli::operator::load_triangles(std::path::Path::new("head.obj")).unwrap();
//! let z = netbridge::cli::closest::closest_npz(&v, &f, &[[0.0, 0.0, 0.0]]).unwrap();
//! assert!(z.get("sqr_distance").is_some());
//! ```

use super::bench::{time_op, BenchReport};
use super::operator::load_triangles;
use super::CliError;
use crate::tensor::{read_tensors, write_npz, Array, Compression, Tensors};
use meshcore::spatial::FaceBvh;
use std::path::PathBuf;

/// Arguments of `meshlam closest`.
#[derive(Debug, clap::Args)]
pub struct ClosestArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// Query points, `Q x 3` (`.npy`, or `points` of an `.npz` / `.safetensors`).
    #[arg(long)]
    points: PathBuf,
    /// Output `.npz`.
    #[arg(long)]
    out: PathBuf,
}

/// Builds the BVH, runs the queries and packs the results.
///
/// ```
/// let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let z = netbridge::cli::closest::closest_npz(&v, &[[0, 1, 2]], &[[0.0, 0.0, 2.0]]).unwrap();
/// assert_eq!(z.get("sqr_distance").unwrap().to_f64_vec().unwrap(), vec![4.0]);
/// ```
pub fn closest_npz(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    points: &[[f64; 3]],
) -> Result<Tensors, CliError> {
    closest_named(positions, faces, points, ["mesh", "points"])
}

/// [`closest_npz`] with errors prefixed by the mesh's and the points' names.
fn closest_named(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    points: &[[f64; 3]],
    [mesh, queries]: [&str; 2],
) -> Result<Tensors, CliError> {
    let bvh =
        FaceBvh::new(positions, faces).map_err(|e| CliError::Invalid(format!("{mesh}: {e}")))?;
    let res = bvh
        .closest_points(points)
        .map_err(|e| CliError::Invalid(format!("{queries}: {e}")))?;
    let q = res.len();
    let arr = |shape: &[usize], v: Vec<f64>| Array::from_vec(shape, v).map_err(CliError::other);
    let mut z = Tensors::new("closest.npz");
    z.insert(
        "face",
        Array::from_vec(
            &[q],
            res.iter().map(|c| c.face as i64).collect::<Vec<i64>>(),
        )
        .map_err(CliError::other)?,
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
fn read_points(path: &std::path::Path) -> Result<Vec<[f64; 3]>, CliError> {
    let t = read_tensors(path).map_err(CliError::other)?;
    let (_, p) = t.pick(&["points"]).map_err(CliError::other)?;
    if p.shape().len() != 2 || p.shape()[1] != 3 {
        return Err(CliError::Invalid(format!(
            "{}: expected shape (Q, 3), got {:?}",
            path.display(),
            p.shape()
        )));
    }
    let flat = p.to_f64_vec().map_err(CliError::other)?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Runs `meshlam closest`.
pub fn run(args: ClosestArgs) -> Result<(), CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let points = read_points(&args.points)?;
    let names = [args.mesh.display(), args.points.display()].map(|n| n.to_string());
    let z = closest_named(&v, &f, &points, [&names[0], &names[1]])?;
    write_npz(&args.out, &z, Compression::Stored).map_err(CliError::other)?;
    crate::cli::out!(
        "{}",
        serde_json::json!({ "queries": points.len(), "faces": f.len() })
    )?;
    Ok(())
}

/// Arguments of `meshlam bench closest`.
#[derive(Debug, clap::Args)]
pub struct BenchClosestArgs {
    /// The mesh file (OBJ).
    mesh: PathBuf,
    /// Number of query points (deterministic pseudo-random, in the padded bounding box).
    #[arg(long, default_value_t = 100_000)]
    points: usize,
    /// Read the query points from this `Q x 3` `.npy` instead (then `--points` is ignored).
    #[arg(long)]
    queries: Option<PathBuf>,
    /// Timed repetitions.
    #[arg(long, default_value_t = 5)]
    repeat: usize,
}

/// Deterministic query points in the bounding box of `v` padded by 10%.
///
/// ```
/// let q = netbridge::cli::closest::bench_points(&[[0.0; 3], [1.0; 3]], 5);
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

/// `meshlam bench closest MESH --points N`: tree build plus N closest-point queries.
pub fn bench_closest(args: BenchClosestArgs) -> Result<BenchReport, CliError> {
    let (v, f) = load_triangles(&args.mesh)?;
    let q = match &args.queries {
        Some(path) => read_points(path)?,
        None => bench_points(&v, args.points),
    };
    time_op("closest", args.repeat, || {
        let bvh = FaceBvh::new(&v, &f).map_err(|e| CliError::Invalid(e.to_string()))?;
        bvh.closest_points(&q)
            .map_err(|e| CliError::Invalid(e.to_string()))
    })
}
