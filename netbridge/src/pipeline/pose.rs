//! What `meshlam pose` runs: a head model posed by a parameters file and named motions, written
//! as a mesh (OBJ with UVs) or as the vertices (`.npy`, float64).
//!
//! `P.npz` holds `shape`, `expression`, `pose` (3 axis-angle values per joint, 15 for FLAME),
//! `translation` (3) and `eyelids` (2); a missing key means zeros, a leading batch dimension poses
//! a batch (written as a `(B, N, 3)` `.npy`). Named motions (`NAME` or `NAME=WEIGHT`) add on top:
//! the built-in head's expression components ([`rig::procedural::EXPRESSION_NAMES`]), and for
//! any model `jaw_open` (0.3 rad per unit), `look_left`, `look_right`, `look_up`, `look_down`
//! (0.3 rad), `nod`, `turn_left`, `turn_right` (0.3 rad of the neck) and `blink` through the
//! eyelid blendshapes when the model has them.

use super::Error;
use crate::model_io::SideFiles;
use crate::tensor::read_tensors;
use rig::lbs::{Frame, Params, PreparedIdentity};
use rig::model::HeadModel;
use std::path::Path;

/// A key's rows: `(batch, values, width)`, or `None` when the key is absent.
type Rows = Option<(usize, Vec<f64>, usize)>;

/// Reads key `key` of `z` as rows of `width` values: `None` if absent, else `(rows, values)`
/// where a 1-D array is one row.
fn rows(z: &crate::tensor::Tensors, key: &str, file: &str) -> Result<Rows, Error> {
    let Some(a) = z.get(key) else { return Ok(None) };
    let v = a
        .to_f64_vec()
        .map_err(|e| Error::Input(format!("{file}: key {key:?}: {e}")))?;
    let (b, w) = match a.shape() {
        [] => (1, 1),
        [w] => (1, *w),
        [b, w] => (*b, *w),
        s => {
            return Err(Error::Input(format!(
                "{file}: key {key:?}: shape {s:?}, expected (n,) or (batch, n)"
            )));
        }
    };
    Ok(Some((b, v, w)))
}

/// The parameter sets of a params file, one per batch row, and whether any key had a leading
/// batch dimension.
pub(crate) fn read_params(path: &Path) -> Result<(Vec<Params>, bool), Error> {
    let file = path.display().to_string();
    let z = read_tensors(path)?;
    let keys = ["shape", "expression", "pose", "translation", "eyelids"];
    let mut cols = Vec::new();
    let mut batch = None;
    let mut batched = false;
    for k in keys {
        let r = rows(&z, k, &file)?;
        if let Some((b, _, _)) = &r {
            let is_2d = z.get(k).is_some_and(|a| a.shape().len() == 2);
            if is_2d {
                batched = true;
                match batch {
                    None => batch = Some(*b),
                    Some(x) if x != *b => {
                        return Err(Error::Input(format!(
                            "{file}: key {k:?} has batch {b}, another key has {x}"
                        )));
                    }
                    _ => {}
                }
            }
        }
        cols.push(r);
    }
    let b = batch.unwrap_or(1);
    let row = |c: &Rows, i: usize| -> Vec<f64> {
        match c {
            None => Vec::new(),
            Some((rb, v, w)) => {
                let i = if *rb == 1 { 0 } else { i };
                v[i * w..(i + 1) * w].to_vec()
            }
        }
    };
    let fixed = |v: Vec<f64>, n: usize, key: &str| -> Result<Vec<f64>, Error> {
        match v.len() {
            0 => Ok(vec![0.0; n]),
            l if l == n => Ok(v),
            l => Err(Error::Input(format!(
                "{file}: key {key:?} has {l} values per row, expected {n}"
            ))),
        }
    };
    let params = (0..b)
        .map(|i| {
            let t = fixed(row(&cols[3], i), 3, "translation")?;
            let e = fixed(row(&cols[4], i), 2, "eyelids")?;
            Ok(Params {
                shape: row(&cols[0], i),
                frame: Frame {
                    expression: row(&cols[1], i),
                    pose: row(&cols[2], i),
                    translation: [t[0], t[1], t[2]],
                    eyelids: [e[0], e[1]],
                },
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok((params, batched))
}

/// Adds the named motion `spec` (`NAME` or `NAME=WEIGHT`) to `p`.
pub(crate) fn apply_named(
    model: &HeadModel,
    builtin: bool,
    spec: &str,
    p: &mut Params,
) -> Result<(), Error> {
    let (name, w) = match spec.split_once('=') {
        Some((n, w)) => {
            let w: f64 = w.parse().map_err(|_| {
                Error::Input(format!("--expression {spec}: weight is not a number"))
            })?;
            if !w.is_finite() {
                return Err(Error::Input(format!(
                    "--expression {spec}: weight is not finite"
                )));
            }
            (n, w)
        }
        None => (spec, 1.0),
    };
    let k = model.n_joints();
    let mut rotate = |joint: usize, axis: usize, angle: f64| -> Result<(), Error> {
        if joint >= k {
            return Err(Error::Input(format!(
                "--expression {name}: the model has no joint {joint}"
            )));
        }
        if p.frame.pose.is_empty() {
            p.frame.pose = vec![0.0; 3 * k];
        }
        p.frame.pose[3 * joint + axis] += angle;
        Ok(())
    };
    let a = 0.3 * w;
    match name {
        "jaw_open" => return rotate(2, 0, a),
        "nod" => return rotate(1, 0, a),
        "turn_left" => return rotate(1, 1, a),
        "turn_right" => return rotate(1, 1, -a),
        "look_down" | "look_up" | "look_left" | "look_right" => {
            let (axis, s) = match name {
                "look_down" => (0, 1.0),
                "look_up" => (0, -1.0),
                "look_left" => (1, 1.0),
                _ => (1, -1.0),
            };
            rotate(3, axis, s * a)?;
            return rotate(4, axis, s * a);
        }
        _ => {}
    }
    if builtin && let Some(i) = rig::procedural::expression_index(name) {
        if p.frame.expression.len() <= i {
            p.frame.expression.resize(i + 1, 0.0);
        }
        p.frame.expression[i] += w;
        return Ok(());
    }
    if name == "blink" && model.eyelids().is_some() {
        p.frame.eyelids[0] += w;
        p.frame.eyelids[1] += w;
        return Ok(());
    }
    let mut known = vec![
        "jaw_open",
        "nod",
        "turn_left",
        "turn_right",
        "look_down",
        "look_up",
        "look_left",
        "look_right",
    ];
    if builtin {
        known.extend(rig::procedural::EXPRESSION_NAMES);
    } else if model.eyelids().is_some() {
        known.push("blink");
    }
    Err(Error::Input(format!(
        "--expression {name}: unknown for this model; known: {}",
        known.join(", ")
    )))
}

/// Poses every parameter set; one vertex list per set.
pub(crate) fn pose_all(model: &HeadModel, params: &[Params]) -> Result<Vec<Vec<[f64; 3]>>, Error> {
    let invalid = |e: rig::lbs::LbsError| Error::from(e).in_context("pose");
    let same_identity = params.windows(2).all(|w| w[0].shape == w[1].shape);
    if same_identity && !params.is_empty() {
        let id = PreparedIdentity::new(model, &params[0].shape).map_err(invalid)?;
        let frames: Vec<Frame> = params.iter().map(|p| p.frame.clone()).collect();
        Ok(id
            .frames::<f64>(&frames)
            .map_err(invalid)?
            .into_iter()
            .map(|p| p.vertices)
            .collect())
    } else {
        Ok(rig::lbs::forward_batch::<f64>(model, params)
            .map_err(invalid)?
            .into_iter()
            .map(|p| p.vertices)
            .collect())
    }
}

/// Frames posed and written at a time by [`write_posed_npy`]: the memory a batch takes is
/// bounded by this many frames whatever its length.
const FRAMES_PER_WRITE: usize = 256;

/// Poses `params` and streams the vertices (`f64`) into an `.npy` file of `shape`, a bounded
/// number of frames at a time; on an error the partial file is removed.
pub(crate) fn write_posed_npy(
    model: &HeadModel,
    params: &[Params],
    shape: &[usize],
    out: &Path,
) -> Result<(), Error> {
    let written = stream_posed_npy(model, params, shape, out);
    if written.is_err() {
        let _ = std::fs::remove_file(out);
    }
    written
}

fn stream_posed_npy(
    model: &HeadModel,
    params: &[Params],
    shape: &[usize],
    out: &Path,
) -> Result<(), Error> {
    use std::io::Write;
    let path = out.display().to_string();
    let io = |e: std::io::Error| Error::io(&path, e);
    let header = crate::tensor::npy_header(crate::tensor::DType::F64, shape, &path)?;
    let file = std::fs::File::create(out).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    w.write_all(&header).map_err(io)?;
    let mut bytes = Vec::new();
    for chunk in params.chunks(FRAMES_PER_WRITE) {
        let posed = pose_all(model, chunk)?;
        bytes.clear();
        for v in posed.iter().flatten().flatten() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&bytes).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Writes a posed model as OBJ with its per-corner UVs (through meshcore's OBJ writer).
pub(crate) fn write_posed_obj(
    model: &HeadModel,
    vertices: &[[f64; 3]],
    out: &Path,
) -> Result<(), Error> {
    let path = out.display().to_string();
    let mut mesh = meshcore::Mesh::from_triangles(vertices.to_vec(), model.faces()).map_err(
        super::within(format!("{path}: the posed model is not a valid mesh")),
    )?;
    if let Some(uv) = model.uvs() {
        let mut col = vec![[0.0f64; 2]; mesh.halfedge_capacity()];
        for (i, t) in uv.faces.iter().enumerate() {
            let corners = mesh.face_corners(meshcore::FaceId(i as u32));
            for k in 0..3 {
                col[corners[k].index()] = uv.coords[t[k] as usize];
            }
        }
        mesh.corner_attributes_mut().insert_values(
            "uv",
            col,
            [0.0, 0.0],
            meshcore::AttributeRule::Interpolate,
        )?;
    }
    let file = std::fs::File::create(out).map_err(|source| Error::io(&path, source))?;
    meshcore::import::write_obj(&mesh, file).map_err(super::within(&path))
}

/// Poses `model_spec` (`builtin` uses the built-in head's expression names) with the parameter
/// sets of `params` (the rest pose without), each plus the named motions of `expressions`, and
/// writes `out`: an `.obj` (one frame) or an `.npy` (`(N, 3)`, or `(B, N, 3)` for a batched
/// parameters file), streamed a bounded number of frames at a time.
pub fn pose_file(
    model_spec: &str,
    side: &SideFiles,
    params: Option<&Path>,
    expressions: &[String],
    out: &Path,
) -> Result<(), Error> {
    let model = crate::model_io::load_model_with(model_spec, side)?;
    let builtin = model_spec == "builtin";
    let (mut params, batched) = match params {
        Some(p) => read_params(p)?,
        None => (vec![Params::default()], false),
    };
    for p in params.iter_mut() {
        for spec in expressions {
            apply_named(&model, builtin, spec, p)?;
        }
    }
    let name = out.display().to_string();
    match out.extension().and_then(|e| e.to_str()) {
        Some("obj") => {
            if params.len() != 1 {
                return Err(Error::Input(format!(
                    "{name}: a batch of {} frames needs a .npy output",
                    params.len()
                )));
            }
            let posed = pose_all(&model, &params)?;
            write_posed_obj(&model, &posed[0], out)
        }
        Some("npy") => {
            let n = model.n_vertices();
            let shape: Vec<usize> = if batched {
                vec![params.len(), n, 3]
            } else {
                vec![n, 3]
            };
            write_posed_npy(&model, &params, &shape, out)
        }
        _ => Err(Error::Input(format!(
            "{name}: the output must end in .obj or .npy"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::{read_npy, write_npz, Array, Compression, Tensors};
    use std::path::PathBuf;

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("meshlam-pose-test-{}-{name}", std::process::id()))
    }

    #[test]
    fn named_expression_writes_an_obj_with_uvs_that_reads_back() {
        let out = temp("smile.obj");
        let motions = ["smile".to_string(), "jaw_open=0.5".to_string()];
        pose_file("builtin", &SideFiles::default(), None, &motions, &out).unwrap();
        let data = meshcore::import::read_obj(&out).unwrap();
        let model = rig::procedural::builtin_head();
        assert_eq!(data.positions.len(), model.n_vertices());
        assert_eq!(data.faces.len(), model.faces().len());
        assert!(data.texcoord_faces.is_some());
        // The file holds the posed vertices (written with round-trip precision).
        let mut p = Params::default();
        apply_named(model, true, "smile", &mut p).unwrap();
        apply_named(model, true, "jaw_open=0.5", &mut p).unwrap();
        let expect = rig::lbs::forward::<f64>(model, &p).unwrap().vertices;
        for (a, b) in data.positions.iter().zip(&expect) {
            assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-12));
        }
        std::fs::remove_file(out).ok();
    }

    #[test]
    fn a_batched_params_file_poses_a_batch_into_npy() {
        let model = rig::procedural::builtin_head();
        let params = temp("p.npz");
        let mut z = Tensors::new("p.npz");
        let expr: Vec<f64> = vec![0.5, 0.0, 0.0, 1.0, -1.0, 0.2];
        z.insert(
            "expression",
            Array::from_vec(&[3, 2], expr.clone()).unwrap(),
        );
        z.insert(
            "translation",
            Array::from_vec(&[3], vec![0.0, 0.1, 0.0]).unwrap(),
        );
        write_npz(&params, &z, Compression::Stored).unwrap();
        let out = temp("p.npy");
        pose_file("builtin", &SideFiles::default(), Some(&params), &[], &out).unwrap();
        let a = read_npy(&out).unwrap();
        assert_eq!(a.shape(), &[3, model.n_vertices(), 3]);
        let v = a.to_f64_vec().unwrap();
        for b in 0..3 {
            let p = Params {
                shape: vec![],
                frame: Frame {
                    expression: expr[2 * b..2 * b + 2].to_vec(),
                    translation: [0.0, 0.1, 0.0],
                    ..Default::default()
                },
            };
            let expect = rig::lbs::forward::<f64>(model, &p).unwrap().vertices;
            for (i, e) in expect.iter().enumerate() {
                for k in 0..3 {
                    assert!((v[(b * model.n_vertices() + i) * 3 + k] - e[k]).abs() < 1e-12);
                }
            }
        }
        std::fs::remove_file(params).ok();
        std::fs::remove_file(out).ok();
    }

    #[test]
    fn a_long_batch_is_written_in_pieces_and_an_overflow_leaves_no_file() {
        let model = rig::procedural::builtin_head();
        let frames = FRAMES_PER_WRITE + 44;
        let expr: Vec<f64> = (0..2 * frames)
            .map(|i| (i % 17) as f64 / 10.0 - 0.8)
            .collect();
        let params = temp("long.npz");
        let mut z = Tensors::new("long.npz");
        z.insert(
            "expression",
            Array::from_vec(&[frames, 2], expr.clone()).unwrap(),
        );
        write_npz(&params, &z, Compression::Stored).unwrap();
        let out = temp("long.npy");
        pose_file("builtin", &SideFiles::default(), Some(&params), &[], &out).unwrap();
        let a = read_npy(&out).unwrap();
        let n = model.n_vertices();
        assert_eq!(a.shape(), &[frames, n, 3]);
        let v = a.to_f64_vec().unwrap();
        for b in [0, FRAMES_PER_WRITE - 1, FRAMES_PER_WRITE, frames - 1] {
            let p = Params {
                shape: vec![],
                frame: Frame {
                    expression: expr[2 * b..2 * b + 2].to_vec(),
                    ..Default::default()
                },
            };
            let expect = rig::lbs::forward::<f64>(model, &p).unwrap().vertices;
            let got = &v[b * n * 3..(b + 1) * n * 3];
            assert!(got.iter().zip(expect.iter().flatten()).all(|(a, e)| a == e));
        }
        // A pose of 1e308 is finite but its rotation is not: an error, and no file.
        let mut z = Tensors::new("far.npz");
        let mut pose = vec![0.0; 2 * 3 * model.n_joints()];
        pose[3 * model.n_joints()] = 1e308;
        z.insert(
            "pose",
            Array::from_vec(&[2, 3 * model.n_joints()], pose).unwrap(),
        );
        write_npz(&params, &z, Compression::Stored).unwrap();
        std::fs::remove_file(&out).ok();
        let e = pose_file("builtin", &SideFiles::default(), Some(&params), &[], &out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("frame 1") || e.contains("not finite"), "{e}");
        assert!(!out.exists());
        std::fs::remove_file(params).ok();
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let model = rig::procedural::builtin_head();
        let mut p = Params::default();
        assert!(apply_named(model, true, "frobnicate", &mut p).is_err());
        assert!(apply_named(model, true, "smile=abc", &mut p).is_err());
        assert!(apply_named(model, true, "smile=inf", &mut p).is_err());
        let out = temp("bad.ply");
        assert!(pose_file("builtin", &SideFiles::default(), None, &[], &out).is_err());
        let params = temp("bad.npz");
        let mut z = Tensors::new("bad.npz");
        z.insert("pose", Array::from_vec(&[4], vec![0.0; 4]).unwrap());
        write_npz(&params, &z, Compression::Stored).unwrap();
        let r = pose_file(
            "builtin",
            &SideFiles::default(),
            Some(&params),
            &[],
            &temp("x.npy"),
        );
        assert!(r.unwrap_err().to_string().contains("pose"));
        std::fs::remove_file(params).ok();
    }
}
