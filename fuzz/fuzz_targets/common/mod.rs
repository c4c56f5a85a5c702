//! The mesh input shared by the `correct` and `remesh` targets: a base mesh (generated, or the
//! repair of an arbitrary face soup), stretched and scaled, then displaced by spikes. Included
//! by each target with `mod common;` (a module, not a target of its own).

use arbitrary::Arbitrary;
use meshcore::import::{import_repair, ImportOptions};
use meshcore::{generate, Mesh};
use sprs::CsMat;

/// The mesh before any deformation.
#[derive(Debug, Arbitrary)]
pub enum Base {
    Grid(u8, u8),
    Icosphere(u8),
    Torus(u8, u8),
    Multi(u8),
    /// A face soup through `import_repair` (small integer coordinates: degenerate and
    /// coplanar faces are common).
    Soup(Vec<[i8; 3]>, Vec<[i8; 3]>),
}

/// The base mesh, compact; `None` when a soup repairs to nothing.
pub fn base_mesh(base: &Base) -> Option<Mesh> {
    let (v, f) = match base {
        Base::Grid(a, b) => generate::grid(1 + *a as usize % 6, 1 + *b as usize % 6),
        Base::Icosphere(l) => generate::icosphere(u32::from(*l % 3)),
        Base::Torus(a, b) => generate::torus(3 + *a as usize % 6, 3 + *b as usize % 6),
        Base::Multi(n) => generate::concat(
            &[
                generate::grid(1 + *n as usize % 4, 2),
                generate::icosphere(0),
            ],
            5.0,
        ),
        Base::Soup(p, f) => {
            let p: Vec<[f64; 3]> = p.iter().take(48).map(|q| q.map(f64::from)).collect();
            let f: Vec<[i32; 3]> = f.iter().take(96).map(|t| t.map(i32::from)).collect();
            let r =
                import_repair(&p, &f, &ImportOptions::default()).expect("repair accepts any soup");
            let mut m = r.mesh;
            m.compact();
            return (m.n_faces() > 0).then_some(m);
        }
    };
    Some(Mesh::from_triangles(v, &f).expect("generated meshes are valid"))
}

/// The mean edge length (0 without edges).
pub fn mean_edge(m: &Mesh) -> f64 {
    let n = m.n_edges().max(1) as f64;
    m.edges().map(|e| m.edge_length(e)).sum::<f64>() / n
}

/// Scales the whole mesh by `2^(scale_exponent / 4)` (tiny and huge coordinates) and axis `k`
/// by `1 + stretch[k] / 32`.
pub fn scale_and_stretch(mesh: &mut Mesh, scale_exponent: i8, stretch: [u8; 3]) {
    let scale = 2f64.powf(f64::from(scale_exponent) / 4.0);
    let stretch = stretch.map(|s| 1.0 + f64::from(s) / 32.0);
    for p in mesh.positions_mut() {
        for k in 0..3 {
            p[k] *= scale * stretch[k];
        }
    }
}

/// Moves vertex `v % n` (n = the vertex capacity) along `dir` by `len / 8` times `h` for the
/// first 16 spikes (so up to 32 `h`); a zero direction is skipped.
pub fn add_spikes(mesh: &mut Mesh, spikes: &[(u16, [i8; 3], u8)], h: f64) {
    let n = mesh.vertex_capacity();
    for &(v, dir, len) in spikes.iter().take(16) {
        let d = dir.map(f64::from);
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if l == 0.0 {
            continue;
        }
        let p = &mut mesh.positions_mut()[v as usize % n];
        for k in 0..3 {
            p[k] += d[k] / l * h * f64::from(len) / 8.0;
        }
    }
}

/// The rows of a provenance matrix `p` (over the vertices of `out`, columns indexing `input`):
/// non-negative and summing to 1; with a `tolerance`, also `V_out = P V_in` to within it in
/// every coordinate. `what` prefixes the messages.
pub fn check_provenance_rows(
    p: &CsMat<f64>,
    input: &[[f64; 3]],
    out: &Mesh,
    tolerance: Option<f64>,
    what: &str,
) {
    for (row, v) in p.outer_iterator().zip(out.vertices()) {
        let sum: f64 = row.iter().map(|(_, w)| *w).sum();
        assert!(
            (sum - 1.0).abs() <= 1e-9,
            "{what}: P row {} sums to {sum}",
            v.0
        );
        assert!(
            row.iter().all(|(_, w)| *w >= 0.0),
            "{what}: negative weight in row {}",
            v.0
        );
        if let Some(tol) = tolerance {
            let mut q = [0.0; 3];
            for (c, w) in row.iter() {
                for k in 0..3 {
                    q[k] += w * input[c][k];
                }
            }
            let got = out.position(v);
            for k in 0..3 {
                assert!(
                    (q[k] - got[k]).abs() <= tol,
                    "{what}: V_out != P V_in at vertex {}: {q:?} vs {got:?}",
                    v.0
                );
            }
        }
    }
}
