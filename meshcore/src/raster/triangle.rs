//! Triangle setup: a face in camera space clipped against the near plane and the guard band,
//! projected, snapped to 1/256 pixel and turned into the screen triangles [`super::band`] draws,
//! with their edge functions and interpolation planes precomputed.

use super::{Camera, Projection, RasterOptions};

/// Subpixel precision of the snapped screen coordinates.
pub(crate) const SUBPIXEL: i64 = 256;
/// The guard band, pixels: faces are clipped to `[-GUARD, GUARD]^2` in screen space, so snapped
/// coordinates stay below 2^28 and the edge functions exact in `i64`.
const GUARD: f64 = (1u64 << 20) as f64;

/// The part of a screen triangle coverage and visibility need (pass 1).
#[derive(Debug, Clone)]
pub(crate) struct Coverage {
    /// Pixel rows and columns of its bounding box, inclusive (not clamped to the image).
    pub rows: [i64; 2],
    /// See `rows`.
    pub cols: [i64; 2],
    /// Edge functions of edges `(b, c)`, `(c, a)`, `(a, b)` in snapped units:
    /// `e(p) = e[0] p_y + e[1] p_x + e[2]`, biased so that a pixel centre is inside where all
    /// three are negative (the top-left rule gives the centres exactly on an edge to one face).
    edges: [[i64; 3]; 3],
    /// The depth key, larger nearer (`1/z` for a perspective camera, `-z` for an orthographic
    /// one), affine in screen space: `[x0, y0, value at (x0, y0), d/dx, d/dy]`.
    key: [f64; 5],
}

impl Coverage {
    /// Edge function `k` at the centre of pixel `(row, col)`.
    #[inline]
    pub(crate) fn edge(&self, k: usize, row: i64, col: i64) -> i64 {
        let e = &self.edges[k];
        e[0] * (row * SUBPIXEL + SUBPIXEL / 2) + e[1] * (col * SUBPIXEL + SUBPIXEL / 2) + e[2]
    }

    /// The change of edge function `k` from one pixel to the next in a row.
    #[inline]
    pub(crate) fn step(&self, k: usize) -> i64 {
        self.edges[k][1] * SUBPIXEL
    }

    /// The depth key at the centre of pixel `(row, col)`, and its change along a row.
    #[inline]
    pub(crate) fn key(&self, row: i64, col: i64) -> (f64, f64) {
        let [x0, y0, v, gx, gy] = self.key;
        (
            v + gx * (col as f64 + 0.5 - x0) + gy * (row as f64 + 0.5 - y0),
            gx,
        )
    }
}

/// The part of a screen triangle interpolation needs (pass 2).
#[derive(Debug, Clone)]
pub(crate) struct Interpolation {
    /// The face it comes from.
    pub face: u32,
    /// The screen position the planes are relative to.
    origin: [f64; 2],
    /// Per corner `k` of the face, the affine function `q_k = value + d/dx dx + d/dy dy`: the
    /// barycentric weight over `z` (perspective), or the weight itself (orthographic).
    planes: [[f64; 3]; 3],
    /// The depth as an affine function the same way (orthographic only).
    depth: [f64; 3],
    perspective: bool,
}

impl Interpolation {
    /// Depth and perspective-correct barycentric coordinates (in the face's corner order) at
    /// the centre of pixel `(row, col)`; `None` where they are not finite.
    #[inline(always)]
    pub(crate) fn sample(&self, row: i64, col: i64) -> Option<(f64, [f64; 3])> {
        let dx = col as f64 + 0.5 - self.origin[0];
        let dy = row as f64 + 0.5 - self.origin[1];
        let at = |p: &[f64; 3]| p[0] + p[1] * dx + p[2] * dy;
        let q = [
            at(&self.planes[0]),
            at(&self.planes[1]),
            at(&self.planes[2]),
        ];
        let (depth, b) = if self.perspective {
            let inv = 1.0 / (q[0] + q[1] + q[2]);
            (inv, [q[0] * inv, q[1] * inv, q[2] * inv])
        } else {
            (at(&self.depth), q)
        };
        // `0 x` is zero exactly when `x` is finite (NaN for infinities and NaN).
        let finite = 0.0 * depth + 0.0 * b[0] + 0.0 * b[1] + 0.0 * b[2] == 0.0;
        (finite && (!self.perspective || depth > 0.0)).then_some((depth, b))
    }
}

/// The screen triangles of a run of faces: coverage and interpolation data, index for index.
#[derive(Debug, Default)]
pub(crate) struct Triangles {
    pub coverage: Vec<Coverage>,
    pub interpolation: Vec<Interpolation>,
}

impl Triangles {
    /// Room for `n` triangles (the faces of a part, most of which give one).
    pub(crate) fn with_capacity(n: usize) -> Self {
        Triangles {
            coverage: Vec::with_capacity(n),
            interpolation: Vec::with_capacity(n),
        }
    }
}

/// Faces per [`Triangles`] part.
pub(crate) const FACES_PER_PART: usize = 2048;
/// Bits of a triangle id that index within a part (a face gives at most five triangles).
const PART_BITS: u32 = 14;

/// The screen triangles of a mesh, set up in parts of [`FACES_PER_PART`] faces; a triangle id is
/// `part << 14 | index within the part`, ascending in face order.
#[derive(Debug, Default)]
pub(crate) struct TriangleSet {
    pub parts: Vec<Triangles>,
}

impl TriangleSet {
    /// Whether the set can number its triangles in a `u32`.
    pub(crate) fn fits(n_faces: usize) -> bool {
        n_faces.div_ceil(FACES_PER_PART) < 1 << (32 - PART_BITS)
    }

    /// Every triangle's id and coverage, in face order.
    pub(crate) fn coverage(&self) -> impl Iterator<Item = (u32, &Coverage)> {
        self.parts.iter().enumerate().flat_map(|(p, part)| {
            let base = (p as u32) << PART_BITS;
            part.coverage
                .iter()
                .enumerate()
                .map(move |(i, c)| (base | i as u32, c))
        })
    }

    /// The coverage of triangle `id`.
    #[inline]
    pub(crate) fn coverage_of(&self, id: u32) -> &Coverage {
        &self.parts[(id >> PART_BITS) as usize].coverage[(id & ((1 << PART_BITS) - 1)) as usize]
    }

    /// The interpolation data of triangle `id`.
    #[inline]
    pub(crate) fn interpolation_of(&self, id: u32) -> &Interpolation {
        &self.parts[(id >> PART_BITS) as usize].interpolation
            [(id & ((1 << PART_BITS) - 1)) as usize]
    }
}

fn edge_f(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn edge_i(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// `x` in 1/256 pixel, rounded half away from zero (`|x|` at most the guard band).
fn snap(x: f64) -> i64 {
    let v = x * SUBPIXEL as f64;
    let t = v as i64;
    let r = v - t as f64;
    if r >= 0.5 {
        t + 1
    } else if r <= -0.5 {
        t - 1
    } else {
        t
    }
}

/// A vertex seen by the camera: camera-space position, and its screen position when it is in
/// front of the near plane and inside the guard band.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projected {
    camera: [f64; 3],
    screen: Option<[f64; 2]>,
    /// `screen` snapped to 1/256 pixel (zero without `screen`).
    snapped: [i64; 2],
}

/// Projects one vertex.
pub(crate) fn project(p: [f64; 3], camera: &Camera) -> Projected {
    let c = camera.to_camera(p);
    let in_front = camera.projection == Projection::Orthographic || c[2] >= camera.near;
    let screen = in_front
        .then(|| camera.project(c))
        .filter(|s| s.iter().all(|x| x.abs() <= GUARD) && c[2].is_finite());
    let snapped = screen.map_or([0; 2], |s| s.map(snap));
    Projected {
        camera: c,
        screen,
        snapped,
    }
}

/// A projected corner: screen position, depth (`z`) and weights of the original corners.
#[derive(Debug, Clone, Copy)]
struct Corner {
    screen: [f64; 2],
    /// `screen` snapped to 1/256 pixel.
    snapped: [i64; 2],
    z: f64,
    weights: [f64; 3],
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Sets up face `face` (its corners projected) and pushes its screen triangles.
pub(crate) fn setup(
    face: u32,
    v: [Projected; 3],
    camera: &Camera,
    options: &RasterOptions,
    out: &mut Triangles,
) {
    let perspective = camera.projection == Projection::Perspective;
    if let [Some(a), Some(b), Some(c)] = v.map(|p| p.screen) {
        let corners = [a, b, c];
        let corners = [0, 1, 2].map(|k| Corner {
            screen: corners[k],
            snapped: v[k].snapped,
            z: v[k].camera[2],
            weights: IDENTITY[k],
        });
        push_fan(face, &corners, perspective, options, out);
        return;
    }
    clip(face, v.map(|p| p.camera), camera, options, out);
}

/// The slow path: clipping against the near plane and the guard band.
fn clip(
    face: u32,
    c: [[f64; 3]; 3],
    camera: &Camera,
    options: &RasterOptions,
    out: &mut Triangles,
) {
    // Polygon vertices: camera position and weights of the original corners.
    let mut poly: Vec<([f64; 3], [f64; 3])> = (0..3).map(|k| (c[k], IDENTITY[k])).collect();
    let perspective = camera.projection == Projection::Perspective;
    if perspective {
        let near = camera.near;
        let mut clipped = Vec::with_capacity(4);
        for k in 0..poly.len() {
            let (a, wa) = poly[k];
            let (b, wb) = poly[(k + 1) % poly.len()];
            let (ina, inb) = (a[2] >= near, b[2] >= near);
            if ina {
                clipped.push((a, wa));
            }
            if ina != inb {
                let s = (near - a[2]) / (b[2] - a[2]);
                let p = [0, 1, 2].map(|i| a[i] + s * (b[i] - a[i]));
                let w = [0, 1, 2].map(|i| wa[i] + s * (wb[i] - wa[i]));
                clipped.push(([p[0], p[1], near], w));
            }
        }
        poly = clipped;
    }
    if poly.len() < 3 {
        return;
    }
    // Screen position plus attributes affine in screen space: 1/z and w/z for a perspective
    // camera (w: the original corner weights), 1, w and z for an orthographic one.
    let mut sp: Vec<([f64; 2], [f64; 5])> = poly
        .iter()
        .map(|(p, w)| {
            let s = camera.project(*p);
            let a = if perspective {
                let iz = 1.0 / p[2];
                [iz, w[0] * iz, w[1] * iz, w[2] * iz, 0.0]
            } else {
                [1.0, w[0], w[1], w[2], p[2]]
            };
            (s, a)
        })
        .collect();
    // Clipped to the guard band in screen space (near-plane corners project far away).
    for axis in 0..2 {
        for sign in [1.0, -1.0] {
            let inside = |v: &([f64; 2], [f64; 5])| sign * v.0[axis] <= GUARD;
            let mut next = Vec::with_capacity(sp.len() + 1);
            for k in 0..sp.len() {
                let (a, b) = (sp[k], sp[(k + 1) % sp.len()]);
                if inside(&a) {
                    next.push(a);
                }
                if inside(&a) != inside(&b) {
                    let u = (sign * GUARD - a.0[axis]) / (b.0[axis] - a.0[axis]);
                    let mut s = [0, 1].map(|i| a.0[i] + u * (b.0[i] - a.0[i]));
                    // Exactly on the band, whatever the rounding of huge coordinates.
                    s[axis] = sign * GUARD;
                    let at = [0, 1, 2, 3, 4].map(|i| a.1[i] + u * (b.1[i] - a.1[i]));
                    next.push((s, at));
                }
            }
            sp = next;
            if sp.len() < 3 {
                return;
            }
        }
    }
    let corners: Vec<Corner> = sp
        .iter()
        .map(|(s, a)| {
            let (z, weights) = if perspective {
                (1.0 / a[0], [a[1] / a[0], a[2] / a[0], a[3] / a[0]])
            } else {
                (a[4], [a[1], a[2], a[3]])
            };
            Corner {
                screen: *s,
                snapped: s.map(snap),
                z,
                weights,
            }
        })
        .collect();
    push_fan(face, &corners, perspective, options, out);
}

/// Pushes the fan of triangles `(0, k, k + 1)` of a convex polygon, each wound front-facing.
fn push_fan(
    face: u32,
    corners: &[Corner],
    perspective: bool,
    options: &RasterOptions,
    out: &mut Triangles,
) {
    let finite = corners.iter().all(|q| {
        q.screen.iter().all(|x| x.abs() <= GUARD * (1.0 + 1e-9))
            && q.z.is_finite()
            && (!perspective || q.z > 0.0)
            && q.weights.iter().all(|x| x.is_finite())
    });
    // Corners whose depth or weights overflowed (coordinates near the f64 range) are dropped
    // rather than drawn with non-finite values.
    if !finite {
        return;
    }
    for k in 1..corners.len() - 1 {
        let (p0, p1, p2) = (
            corners[0].snapped,
            corners[k].snapped,
            corners[k + 1].snapped,
        );
        // Wound to negative area (counter-clockwise on the y-down screen: front-facing).
        let area = edge_i(p0, p1, p2);
        if area == 0 {
            continue;
        }
        let front = area < 0;
        if options.cull_back_faces && !front {
            continue;
        }
        let idx = if front { [0, k, k + 1] } else { [0, k + 1, k] };
        let q = idx.map(|i| corners[i]);
        let xy = if front { [p0, p1, p2] } else { [p0, p2, p1] };
        if let Some((c, i)) = triangle(face, q, xy, perspective) {
            out.coverage.push(c);
            out.interpolation.push(i);
        }
    }
}

fn triangle(
    face: u32,
    q: [Corner; 3],
    xy: [[i64; 2]; 3],
    perspective: bool,
) -> Option<(Coverage, Interpolation)> {
    let s = SUBPIXEL;
    let pixel = |v: i64| (v - s / 2).div_euclid(s);
    let lo = |k: usize| pixel(xy.iter().map(|p| p[k]).min().unwrap_or(0));
    let hi = |k: usize| pixel(xy.iter().map(|p| p[k]).max().unwrap_or(0));
    let [a, b, c] = xy;
    let edges = [(b, c), (c, a), (a, b)].map(|(a, b)| {
        let d = [b[0] - a[0], b[1] - a[1]];
        // Counter-clockwise on a y-down screen: the top edge runs right to left, left edges
        // run down. For the reversed edge of a neighbour exactly one of the two holds.
        let top_left = (d[1] == 0 && d[0] < 0) || d[1] > 0;
        // d_x (p_y - a_y) - d_y (p_x - a_x) - bias.
        [d[0], -d[1], d[1] * a[0] - d[0] * a[1] - i64::from(top_left)]
    });
    // The exact positions interpolate; a sliver whose exact area does not have the snapped
    // one's sign (or is too small to invert) interpolates over the snapped positions instead.
    let exact = q.map(|c| c.screen);
    let snapped = xy.map(|p| p.map(|x| x as f64 / s as f64));
    let area_exact = edge_f(exact[0], exact[1], exact[2]);
    let (corners, inv_area) = if area_exact < 0.0 && (1.0 / area_exact).is_finite() {
        (exact, 1.0 / area_exact)
    } else {
        (snapped, 1.0 / edge_f(snapped[0], snapped[1], snapped[2]))
    };
    // The weights' gradients: d edge_f(u, v, p) / dp = (-(v_y - u_y), v_x - u_x).
    let [fa, fb, fc] = corners;
    let grads = [(fb, fc), (fc, fa), (fa, fb)]
        .map(|(u, v)| [-(v[1] - u[1]) * inv_area, (v[0] - u[0]) * inv_area]);
    let scale = q.map(|c| if perspective { 1.0 / c.z } else { 1.0 });
    let planes = [0, 1, 2].map(|k| {
        let at_origin = if k == 0 { scale[0] } else { 0.0 };
        [at_origin, grads[k][0] * scale[k], grads[k][1] * scale[k]]
    });
    // The depth as a plane (orthographic only: it is not affine in perspective).
    let depth = [0, 1, 2].map(|j| (0..3).map(|i| q[i].z * planes[i][j]).sum::<f64>());
    // Key: the sum of the planes (1/z), or minus the depth.
    let key_of = |j: usize| -> f64 {
        if perspective {
            (0..3).map(|k| planes[k][j]).sum()
        } else {
            -depth[j]
        }
    };
    let key = [fa[0], fa[1], key_of(0), key_of(1), key_of(2)];
    let finite = key
        .iter()
        .chain(planes.iter().flatten())
        .all(|x| x.is_finite());
    if !finite {
        return None;
    }
    let coverage = Coverage {
        rows: [lo(1), hi(1)],
        cols: [lo(0), hi(0)],
        edges,
        key,
    };
    // The planes of the face's corners: each screen corner's weights of the face's corners
    // (a permutation for an unclipped face, so the planes are carried over exactly).
    let mix =
        |k: usize| [0, 1, 2].map(|j| (0..3).map(|i| q[i].weights[k] * planes[i][j]).sum::<f64>());
    let interpolation = Interpolation {
        face,
        origin: fa,
        planes: [mix(0), mix(1), mix(2)],
        depth,
        perspective,
    };
    Some((coverage, interpolation))
}
