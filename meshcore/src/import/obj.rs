//! Wavefront OBJ: reading (positions, texture coordinates with their own index buffer, faces;
//! polygons fan-triangulated) and writing (`v`, `vt`, `f v/vt`).
//!
//! The reader keeps the file's vertex numbering exactly: vertex `i` is the `i`-th `v` line,
//! unreferenced vertices included, and indices are stored as written (0-based, relative
//! indices resolved) so that an out-of-range index reaches the defect report instead of
//! failing the parse. Coordinates are parsed as `f64`; `nan` and `inf` are accepted and reported
//! as non-finite vertices. `vn`, `vp`, `l`, `p`, groups, objects, smoothing groups and
//! materials are ignored. (A hand-written reader rather than `tobj`: `tobj` renumbers
//! vertices by first use per object, which loses the file's numbering.)
//!
//! The writer prints every float with Rust's shortest round-trip formatting, so
//! read -> write -> read gives bit-identical positions, the same faces and the same per-corner UVs.
//!
//! ```
//! use meshcore::import::{obj_to_mesh, parse_obj, write_obj, ImportMode, ImportOptions};
//! let text = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";
//! let data = parse_obj(text).unwrap();
//! assert_eq!(data.faces, vec![[0, 1, 2], [0, 2, 3]]);
//! let mesh = obj_to_mesh(&data, ImportMode::Strict, &ImportOptions::default()).unwrap().mesh;
//! assert!(mesh.corner_attributes().contains("uv"));
//! let mut out = Vec::new();
//! write_obj(&mesh, &mut out).unwrap();
//! assert_eq!(parse_obj(&out).unwrap().faces, data.faces);
//! ```

use super::defects::analyze;
use super::repair::{
    repair_arrays, DropReason, DroppedFace, RepairReport, Repaired, RepairedArrays,
};
use super::{ImportError, ImportMode, ImportOptions};
use crate::attributes::AttributeRule;
use crate::handles::FaceId;
use crate::mesh::Mesh;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// The geometry of an OBJ file, as written in it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjData {
    /// One entry per `v` line, in file order.
    pub positions: Vec<[f64; 3]>,
    /// One entry per `vt` line (`u`, `v`; a missing `v` is 0).
    pub texcoords: Vec<[f64; 2]>,
    /// Triangles (polygons fan-triangulated from their first corner) as 0-based position
    /// indices; may be out of range.
    pub faces: Vec<[i64; 3]>,
    /// The matching 0-based texture coordinate indices, when every face corner has one.
    pub texcoord_faces: Option<Vec<[i64; 3]>>,
    /// The 1-based line number of the `f` statement of each triangle.
    pub face_lines: Vec<u32>,
}

/// An error reading or writing an OBJ file.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file (empty for a writer).
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A line could not be parsed.
    #[error("line {line}: {message}")]
    Parse {
        /// The 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Some face corners have texture coordinates and others do not.
    #[error("line {line}: faces mix corners with and without texture coordinates")]
    MixedTexcoords {
        /// The 1-based line of the first face that disagrees with the earlier ones.
        line: usize,
    },
}

/// Reads an OBJ file.
///
/// ```no_run
/// let data = meshcore::import::read_obj("head.obj").unwrap();
/// println!("{} vertices, {} triangles", data.positions.len(), data.faces.len());
/// ```
pub fn read_obj(path: impl AsRef<Path>) -> Result<ObjData, ObjError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| ObjError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_obj(&bytes)
}

fn parse_err(line: usize, message: impl Into<String>) -> ObjError {
    ObjError::Parse {
        line,
        message: message.into(),
    }
}

/// Resolves a 1-based (or negative, relative) OBJ index against `count` elements so far.
fn resolve(token: &str, count: usize, line: usize) -> Result<i64, ObjError> {
    let x: i64 = token
        .parse()
        .map_err(|_| parse_err(line, format!("bad index {token:?}")))?;
    Ok(if x < 0 { count as i64 + x } else { x - 1 })
}

/// The lines of `bytes`, each ended by `\n`, `\r\n` or a lone `\r` (classic Mac files), without
/// their ends.
fn lines(bytes: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut rest = Some(bytes);
    std::iter::from_fn(move || {
        let b = rest?;
        match b.iter().position(|&c| c == b'\n' || c == b'\r') {
            None => {
                rest = None;
                Some(b)
            }
            Some(i) => {
                let skip = if b[i] == b'\r' && b.get(i + 1) == Some(&b'\n') {
                    2
                } else {
                    1
                };
                rest = Some(&b[i + skip..]);
                Some(&b[..i])
            }
        }
    })
}

/// Parses OBJ text from bytes; see the [module doc](self) for what is kept.
///
/// ```
/// let data = meshcore::import::parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").unwrap();
/// assert_eq!(data.faces, vec![[0, 1, 2]]);
/// assert!(data.texcoord_faces.is_none());
/// ```
pub fn parse_obj(bytes: &[u8]) -> Result<ObjData, ObjError> {
    let mut d = ObjData::default();
    let mut uv_faces: Vec<[i64; 3]> = Vec::new();
    // Whether the faces so far have texture coordinates (None before the first face).
    let mut with_uv: Option<bool> = None;
    let mut corners: Vec<(i64, Option<i64>)> = Vec::new();
    for (li, raw) in lines(bytes).enumerate() {
        let line = li + 1;
        let text = std::str::from_utf8(raw).map_err(|_| parse_err(line, "not valid UTF-8"))?;
        let text = text.split('#').next().unwrap_or("");
        let mut tokens = text.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let mut c = [0.0f64; 3];
                for x in &mut c {
                    let t = tokens
                        .next()
                        .ok_or_else(|| parse_err(line, "a vertex needs 3 coordinates"))?;
                    *x = t
                        .parse()
                        .map_err(|_| parse_err(line, format!("bad coordinate {t:?}")))?;
                }
                d.positions.push(c);
            }
            "vt" => {
                let mut c = [0.0f64; 2];
                for (i, x) in c.iter_mut().enumerate() {
                    match tokens.next() {
                        Some(t) => {
                            *x = t.parse().map_err(|_| {
                                parse_err(line, format!("bad texture coordinate {t:?}"))
                            })?
                        }
                        None if i == 0 => {
                            return Err(parse_err(line, "a texture coordinate needs a value"));
                        }
                        None => {}
                    }
                }
                d.texcoords.push(c);
            }
            "f" => {
                corners.clear();
                for tok in tokens {
                    let mut parts = tok.split('/');
                    let v = parts
                        .next()
                        .filter(|s| !s.is_empty())
                        .ok_or_else(|| parse_err(line, format!("bad face corner {tok:?}")))?;
                    let v = resolve(v, d.positions.len(), line)?;
                    let vt = match parts.next() {
                        Some(s) if !s.is_empty() => Some(resolve(s, d.texcoords.len(), line)?),
                        _ => None,
                    };
                    if let Some(vn) = parts.next()
                        && !vn.is_empty()
                    {
                        vn.parse::<i64>()
                            .map_err(|_| parse_err(line, format!("bad normal index {vn:?}")))?;
                    }
                    if parts.next().is_some() {
                        return Err(parse_err(line, format!("bad face corner {tok:?}")));
                    }
                    corners.push((v, vt));
                }
                if corners.len() < 3 {
                    return Err(parse_err(line, "a face needs at least 3 corners"));
                }
                let has = corners[0].1.is_some();
                if corners.iter().any(|c| c.1.is_some() != has) || with_uv.is_some_and(|w| w != has)
                {
                    return Err(ObjError::MixedTexcoords { line });
                }
                with_uv = Some(has);
                let line32 = u32::try_from(line).unwrap_or(u32::MAX);
                for i in 1..corners.len() - 1 {
                    let tri = [corners[0], corners[i], corners[i + 1]];
                    d.faces.push(tri.map(|c| c.0));
                    if has {
                        uv_faces.push(tri.map(|c| c.1.unwrap_or(-1)));
                    }
                    d.face_lines.push(line32);
                }
            }
            _ => {}
        }
    }
    if with_uv == Some(true) {
        d.texcoord_faces = Some(uv_faces);
    }
    Ok(d)
}

/// Builds a mesh from OBJ data in the given mode and attaches the UVs (when the file has
/// them) as the per-corner attribute `"uv"` (`[f64; 2]`, interpolated by edits).
///
/// In strict mode the returned report is empty and the maps are identities.
///
/// ```
/// use meshcore::import::{obj_to_mesh, parse_obj, ImportMode, ImportOptions};
/// // Two triangles, the second wound backwards.
/// let data = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n").unwrap();
/// assert!(obj_to_mesh(&data, ImportMode::Strict, &ImportOptions::default()).is_err());
/// let r = obj_to_mesh(&data, ImportMode::Repair, &ImportOptions::default()).unwrap();
/// assert_eq!(r.report.flipped_faces, vec![1]);
/// ```
pub fn obj_to_mesh(
    data: &ObjData,
    mode: ImportMode,
    opts: &ImportOptions,
) -> Result<Repaired, ImportError> {
    if let Some(tf) = &data.texcoord_faces {
        let n = data.texcoords.len();
        for (f, t) in tf.iter().enumerate() {
            for (k, &x) in t.iter().enumerate() {
                if x < 0 || x >= n as i64 {
                    return Err(ImportError::TexcoordOutOfRange {
                        face: f as u32,
                        corner: k as u8,
                        value: x,
                        n_texcoords: n,
                    });
                }
            }
        }
    }
    // Faces using a non-finite texture coordinate (face, corner, texcoord): dropped like faces
    // on a non-finite vertex.
    let mut bad_uv: Vec<(u32, u8, u32)> = Vec::new();
    if let Some(tf) = &data.texcoord_faces {
        for (f, t) in tf.iter().enumerate() {
            let finite = |k: usize| data.texcoords[t[k] as usize].iter().all(|x| x.is_finite());
            if let Some(k) = (0..3).find(|&k| !finite(k)) {
                bad_uv.push((f as u32, k as u8, t[k] as u32));
            }
        }
    }
    let arrays = match mode {
        ImportMode::Repair => {
            let drops: Vec<DroppedFace> = bad_uv
                .iter()
                .map(|&(face, corner, texcoord)| DroppedFace {
                    face,
                    reason: DropReason::NonFiniteTexcoord { corner, texcoord },
                })
                .collect();
            repair_arrays(&data.positions, &data.faces, opts, &drops)?
        }
        ImportMode::Strict if !bad_uv.is_empty() => {
            let (face, corner, texcoord) = bad_uv[0];
            return Err(ImportError::TexcoordNonFinite {
                face,
                corner,
                texcoord,
            });
        }
        ImportMode::Strict => {
            let a = analyze(&data.positions, &data.faces, opts)?;
            if !a.report.is_clean() {
                return Err(ImportError::Defects(Box::new(a.report)));
            }
            let report = RepairReport {
                before: a.report.clone(),
                after: a.report,
                ..RepairReport::default()
            };
            RepairedArrays {
                positions: data.positions.clone(),
                vertex_map: (0..data.positions.len() as u32).collect(),
                face_map: (0..a.tris.len() as u32).collect(),
                corner_map: vec![[0, 1, 2]; a.tris.len()],
                tris: a.tris,
                report,
            }
        }
    };
    let mut r = arrays.into_mesh()?;
    if let Some(tf) = &data.texcoord_faces {
        let mut uv = vec![[0.0f64; 2]; r.mesh.halfedge_capacity()];
        for (i, (&f_in, cmap)) in r.face_map.iter().zip(&r.corner_map).enumerate() {
            let corners = r.mesh.face_corners(FaceId(i as u32));
            for k in 0..3 {
                let t = tf[f_in as usize][cmap[k] as usize];
                uv[corners[k].index()] = data.texcoords[t as usize];
            }
        }
        r.mesh
            .corner_attributes_mut()
            .insert_values("uv", uv, [0.0, 0.0], AttributeRule::Interpolate)
            .map_err(ImportError::Attribute)?;
    }
    Ok(r)
}

/// Writes `mesh` as OBJ: live vertices in index order (`v`), the distinct per-corner `"uv"`
/// values in order of first use (`vt`, only when the mesh has a `[f64; 2]` corner attribute
/// named `uv`), and live faces (`f v/vt`, 1-based).
///
/// ```
/// use meshcore::{import::write_obj, Mesh};
/// let m = Mesh::from_triangles(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.1, 0.0]], &[[0, 1, 2]]).unwrap();
/// let mut out = Vec::new();
/// write_obj(&m, &mut out).unwrap();
/// assert!(String::from_utf8(out).unwrap().contains("v 0.0 0.1 0.0\nf 1 2 3\n"));
/// ```
pub fn write_obj<W: Write>(mesh: &Mesh, writer: W) -> Result<(), ObjError> {
    let io = |source| ObjError::Io {
        path: String::new(),
        source,
    };
    let mut w = std::io::BufWriter::new(writer);
    let mut remap = vec![u32::MAX; mesh.vertex_capacity()];
    writeln!(
        w,
        "# meshlam: {} vertices, {} faces",
        mesh.n_vertices(),
        mesh.n_faces()
    )
    .map_err(io)?;
    for (i, v) in mesh.vertices().enumerate() {
        remap[v.index()] = i as u32 + 1;
        let p = mesh.position(v);
        writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2]).map_err(io)?;
    }
    let uv = mesh.corner_attributes().get::<[f64; 2]>("uv").ok();
    match uv {
        Some(uv) => {
            let mut index: HashMap<[u64; 2], u32> = HashMap::new();
            let mut values: Vec<[f64; 2]> = Vec::new();
            let mut corner_vt = Vec::with_capacity(mesh.n_faces());
            for f in mesh.faces() {
                let mut t = [0u32; 3];
                for (k, h) in mesh.face_corners(f).into_iter().enumerate() {
                    let val = uv[h.index()];
                    t[k] = *index
                        .entry([val[0].to_bits(), val[1].to_bits()])
                        .or_insert_with(|| {
                            values.push(val);
                            values.len() as u32
                        });
                }
                corner_vt.push(t);
            }
            for val in &values {
                writeln!(w, "vt {:?} {:?}", val[0], val[1]).map_err(io)?;
            }
            for (f, t) in mesh.faces().zip(corner_vt) {
                let v = mesh.face_vertices(f).map(|v| remap[v.index()]);
                writeln!(w, "f {}/{} {}/{} {}/{}", v[0], t[0], v[1], t[1], v[2], t[2])
                    .map_err(io)?;
            }
        }
        None => {
            for f in mesh.faces() {
                let v = mesh.face_vertices(f).map(|v| remap[v.index()]);
                writeln!(w, "f {} {} {}", v[0], v[1], v[2]).map_err(io)?;
            }
        }
    }
    w.flush().map_err(io)
}

/// Writes `mesh` to an OBJ file (see [`write_obj`]).
///
/// ```no_run
/// # let mesh = meshcore::Mesh::new();
/// meshcore::import::save_obj(&mesh, "out.obj").unwrap();
/// ```
pub fn save_obj(mesh: &Mesh, path: impl AsRef<Path>) -> Result<(), ObjError> {
    let path = path.as_ref();
    let file = std::fs::File::create(path).map_err(|source| ObjError::Io {
        path: path.display().to_string(),
        source,
    })?;
    write_obj(mesh, file).map_err(|e| match e {
        ObjError::Io { source, .. } => ObjError::Io {
            path: path.display().to_string(),
            source,
        },
        other => other,
    })
}
