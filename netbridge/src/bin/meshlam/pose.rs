//! `meshlam pose MODEL [--params P.npz] [--expression NAME[=W]]... --out POSED.obj|POSED.npy`:
//! poses a head model and writes the mesh (OBJ with UVs) or the vertices (`.npy`, float64).
//!
//! `P.npz` holds `shape`, `expression`, `pose` (3 axis-angle values per joint, 15 for FLAME),
//! `translation` (3) and `eyelids` (2); a missing key means zeros, a leading batch dimension poses
//! a batch (written as a `(B, N, 3)` `.npy`). `--expression` adds named motions on top:
//! the built-in head's expression components ([`rig::procedural::EXPRESSION_NAMES`]), and for
//! any model `jaw_open` (0.3 rad per unit), `look_left`, `look_right`, `look_up`, `look_down`
//! (0.3 rad), `nod`, `turn_left`, `turn_right` (0.3 rad of the neck) and `blink` through the
//! eyelid blendshapes when the model has them.

use super::CliError;
use crate::tensor::read_tensors;
use rig::lbs::{Frame, Params, PreparedIdentity};
use rig::model::HeadModel;
use std::path::{Path, PathBuf};

/// Arguments of `meshlam pose`.
#[derive(Debug, clap::Args)]
pub struct PoseArgs {
    /// The model: `builtin`, a FLAME `.pkl` or an open-layout `.npz` / `.safetensors`.
    model: String,
    /// Parameters: an `.npz` or `.safetensors` with `shape`, `expression`, `pose`, `translation`,
    /// `eyelids`.
    #[arg(long)]
    params: Option<PathBuf>,
    /// A named motion, optionally weighted (`smile`, `smile=0.5`, `jaw_open`, `blink` ...); repeatable.
    #[arg(long = "expression", value_name = "NAME[=WEIGHT]")]
    expression: Vec<String>,
    /// Output: `.obj` (mesh with UVs, one frame) or `.npy` (vertices, float64).
    #[arg(long)]
    out: PathBuf,
}

/// A key's rows: `(batch, values, width)`, or `None` when the key is absent.
type Rows = Option<(usize, Vec<f64>, usize)>;

/// Reads key `key` of `z` as rows of `width` values: `None` if absent, else `(rows, values)`
/// where a 1-D array is one row.
fn rows(z: &crate::tensor::Tensors, key: &str, file: &str) -> Result<Rows, CliError> {
    let Some(a) = z.get(key) else { return Ok(None) };
    let v = a
        .to_f64_vec()
        .map_err(|e| CliError::Invalid(format!("{file}: key {key:?}: {e}")))?;
    let (b, w) = match a.shape() {
        [] => (1, 1),
        [w] => (1, *w),
        [b, w] => (*b, *w),
        s => {
            return Err(CliError::Invalid(format!(
                "{file}: key {key:?}: shape {s:?}, expected (n,) or (batch, n)"
            )));
        }
    };
    Ok(Some((b, v, w)))
}

/// The parameter sets of a params file, one per batch row, and whether any key had a leading
/// batch dimension.
pub fn read_params(path: &Path) -> Result<(Vec<Params>, bool), CliError> {
    let file = path.display().to_string();
    let z = read_tensors(path).map_err(|e| CliError::Invalid(e.to_string()))?;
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
                        return Err(CliError::Invalid(format!(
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
    let fixed = |v: Vec<f64>, n: usize, key: &str| -> Result<Vec<f64>, CliError> {
        match v.len() {
            0 => Ok(vec![0.0; n]),
            l if l == n => Ok(v),
            l => Err(CliError::Invalid(format!(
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
        .collect::<Result<Vec<_>, CliError>>()?;
    Ok((params, batched))
}

/// Adds the named motion `spec` (`NAME` or `NAME=WEIGHT`) to `p`.
pub fn apply_named(
    model: &HeadModel,
    builtin: bool,
    spec: &str,
    p: &mut Params,
) -> Result<(), CliError> {
    let (name, w) = match spec.split_once('=') {
        Some((n, w)) => {
            let w: f64 = w.parse().map_err(|_| {
                CliError::Invalid(format!("--expression {spec}: weight is not a number"))
            })?;
            if !w.is_finite() {
                return Err(CliError::Invalid(format!(
                    "--expression {spec}: weight is not finite"
                )));
            }
            (n, w)
        }
        None => (spec, 1.0),
    };
    let k = model.n_joints();
    let mut rotate = |joint: usize, axis: usize, angle: f64| -> Result<(), CliError> {
        if joint >= k {
            return Err(CliError::Invalid(format!(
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
    Err(CliError::Invalid(format!(
        "--expression {name}: unknown for this model; known: {}",
        known.join(", ")
    )))
}

/// Poses every parameter set; one vertex list per set.
pub fn pose_all(model: &HeadModel, params: &[Params]) -> Result<Vec<Vec<[f64; 3]>>, CliError> {
    let invalid = |e: rig::lbs::LbsError| CliError::Invalid(format!("pose: {e}"));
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
fn write_posed_npy(
    model: &HeadModel,
    params: &[Params],
    shape: &[usize],
    out: &Path,
) -> Result<(), CliError> {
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
) -> Result<(), CliError> {
    use std::io::Write;
    let path = out.display().to_string();
    let io = |e: std::io::Error| CliError::Invalid(format!("{path}: {e}"));
    let header = crate::tensor::npy_header(crate::tensor::DType::F64, shape, &path)
        .map_err(|e| CliError::Invalid(e.to_string()))?;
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
pub fn write_posed_obj(
    model: &HeadModel,
    vertices: &[[f64; 3]],
    out: &Path,
) -> Result<(), CliError> {
    let path = out.display().to_string();
    let mut mesh =
        meshcore::Mesh::from_triangles(vertices.to_vec(), model.faces()).map_err(|e| {
            CliError::Invalid(format!("{path}: the posed model is not a valid mesh: {e}"))
        })?;
    if let Some(uv) = model.uvs() {
        let mut col = vec![[0.0f64; 2]; mesh.halfedge_capacity()];
        for (i, t) in uv.faces.iter().enumerate() {
            let corners = mesh.face_corners(meshcore::FaceId(i as u32));
            for k in 0..3 {
                col[corners[k].index()] = uv.coords[t[k] as usize];
            }
        }
        mesh.corner_attributes_mut()
            .insert_values("uv", col, [0.0, 0.0], meshcore::AttributeRule::Interpolate)
            .map_err(CliError::other)?;
    }
    let file = std::fs::File::create(out).map_err(|source| CliError::Io {
        path: path.clone(),
        source,
    })?;
    meshcore::import::write_obj(&mesh, file).map_err(|e| CliError::Invalid(format!("{path}: {e}")))
}

/// Runs `meshlam pose`.
pub fn run(args: PoseArgs) -> Result<(), CliError> {
    let model =
        crate::model_io::load_model(&args.model).map_err(|e| CliError::Invalid(e.to_string()))?;
    let builtin = args.model == "builtin";
    let (mut params, batched) = match &args.params {
        Some(p) => read_params(p)?,
        None => (vec![Params::default()], false),
    };
    for p in params.iter_mut() {
        for spec in &args.expression {
            apply_named(&model, builtin, spec, p)?;
        }
    }
    let out = args.out.display().to_string();
    match args.out.extension().and_then(|e| e.to_str()) {
        Some("obj") => {
            if params.len() != 1 {
                return Err(CliError::Invalid(format!(
                    "{out}: a batch of {} frames needs a .npy output",
                    params.len()
                )));
            }
            let posed = pose_all(&model, &params)?;
            write_posed_obj(&model, &posed[0], &args.out)
        }
        Some("npy") => {
            let n = model.n_vertices();
            let shape: Vec<usize> = if batched {
                vec![params.len(), n, 3]
            } else {
                vec![n, 3]
            };
            write_posed_npy(&model, &params, &shape, &args.out)
        }
        _ => Err(CliError::Invalid(format!(
            "{out}: the output must end in .obj or .npy"
        ))),
    }
}

/// Arguments of `meshlam bench lbs`.
#[derive(Debug, clap::Args)]
pub struct LbsBenchArgs {
    /// The model: `builtin`, a FLAME `.pkl`, an open-layout `.npz` / `.safetensors`, or
    /// `synthetic` (FLAME-size random bases: 5023 vertices, 300 + 100 components, 5 joints).
    model: String,
    /// Frames posed per repetition: 1 times one frame single-threaded, more times the batched
    /// product (the bases read once per batch, vertex ranges in parallel).
    #[arg(long, default_value_t = 1)]
    batch: usize,
    /// Timed repetitions.
    #[arg(long, default_value_t = 20)]
    repeat: usize,
    /// Store the bases in single precision (f64 accumulation either way).
    #[arg(long)]
    f32: bool,
}

/// Runs `meshlam bench lbs`: the identity is prepared once (not timed); each repetition poses
/// `batch` frames with random expression and pose (fixed seed) into reused buffers, then copies
/// the bytes one frame must read (blocked bases, skin weights, shaped template) with a memcpy,
/// so both are timed in the same process, interleaved. The memcpy figure is printed first as its
/// own JSON line (`op` `lbs_memcpy`, with `bytes` and the ratios frame / memcpy); the last line
/// is the usual report.
pub fn bench_lbs(args: LbsBenchArgs) -> Result<super::bench::BenchReport, CliError> {
    use rig::synthetic::{synthetic_model, SplitMix64, SyntheticSize};
    use std::hint::black_box;
    use std::time::Instant;
    if args.batch == 0 {
        return Err(CliError::Invalid("--batch must be at least 1".into()));
    }
    if args.repeat == 0 {
        return Err(CliError::Invalid("--repeat must be at least 1".into()));
    }
    let model = if args.model == "synthetic" {
        synthetic_model(SyntheticSize::FLAME, 1, args.f32)
    } else {
        let m = crate::model_io::load_model(&args.model)
            .map_err(|e| CliError::Invalid(e.to_string()))?;
        if args.f32 {
            m.with_f32_bases()
        } else {
            m
        }
    };
    let invalid = |e: rig::lbs::LbsError| CliError::Invalid(format!("pose: {e}"));
    let mut rng = SplitMix64::new(7);
    let shape: Vec<f64> = (0..model.n_shape()).map(|_| rng.symmetric(1.0)).collect();
    let id = PreparedIdentity::new(&model, &shape).map_err(invalid)?;
    let frames: Vec<Frame> = (0..args.batch)
        .map(|_| Frame {
            expression: (0..model.n_expression())
                .map(|_| rng.symmetric(1.0))
                .collect(),
            pose: (0..model.n_pose()).map(|_| rng.symmetric(0.2)).collect(),
            ..Default::default()
        })
        .collect();
    let n = model.n_vertices();
    let mut ws = rig::lbs::FrameWorkspace::new();
    let mut out = vec![[0.0f64; 3]; n];
    let mut outs = vec![vec![[0.0f64; 3]; n]; if args.batch > 1 { args.batch } else { 0 }];
    let mut pose_all = || -> Result<(), CliError> {
        if args.batch == 1 {
            id.frame_with(&frames[0], &mut ws, &mut out)
                .map_err(invalid)
        } else {
            id.frames_into(&frames, &mut outs)
                .map(|_| ())
                .map_err(invalid)
        }
    };
    let bytes = id.frame_bytes();
    let src = vec![1u8; bytes];
    let mut dst = vec![0u8; bytes];
    // Warm-up: builds the blocked layout, faults the pages in.
    pose_all()?;
    dst.copy_from_slice(&src);
    let mut t_pose = Vec::with_capacity(args.repeat);
    let mut t_copy = Vec::with_capacity(args.repeat);
    for _ in 0..args.repeat {
        let start = Instant::now();
        pose_all()?;
        t_pose.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        dst.copy_from_slice(black_box(&src));
        black_box(&mut dst);
        t_copy.push(start.elapsed().as_secs_f64());
    }
    let (median, min) = super::bench::median_and_min(t_pose);
    let (copy_median, copy_min) = super::bench::median_and_min(t_copy);
    let memcpy = serde_json::json!({
        "op": "lbs_memcpy",
        "bytes": bytes,
        "repeat": args.repeat,
        "median_seconds": copy_median,
        "min_seconds": copy_min,
        "frame_over_memcpy_median": median / copy_median,
        "frame_over_memcpy_min": min / copy_min,
    });
    crate::cli::out!("{memcpy}")?;
    Ok(super::bench::BenchReport {
        op: "lbs".into(),
        repeat: args.repeat,
        median_seconds: median,
        min_seconds: min,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::{read_npy, write_npz, Array, Compression, Tensors};

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("meshlam-pose-test-{}-{name}", std::process::id()))
    }

    #[test]
    fn named_expression_writes_an_obj_with_uvs_that_reads_back() {
        let out = temp("smile.obj");
        let args = PoseArgs {
            model: "builtin".into(),
            params: None,
            expression: vec!["smile".into(), "jaw_open=0.5".into()],
            out: out.clone(),
        };
        run(args).unwrap();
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
        run(PoseArgs {
            model: "builtin".into(),
            params: Some(params.clone()),
            expression: vec![],
            out: out.clone(),
        })
        .unwrap();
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
        let args = |params: &Path, out: &Path| PoseArgs {
            model: "builtin".into(),
            params: Some(params.to_path_buf()),
            expression: vec![],
            out: out.to_path_buf(),
        };
        run(args(&params, &out)).unwrap();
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
        let e = run(args(&params, &out)).unwrap_err().to_string();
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
        assert!(run(PoseArgs {
            model: "builtin".into(),
            params: None,
            expression: vec![],
            out
        })
        .is_err());
        let params = temp("bad.npz");
        let mut z = Tensors::new("bad.npz");
        z.insert("pose", Array::from_vec(&[4], vec![0.0; 4]).unwrap());
        write_npz(&params, &z, Compression::Stored).unwrap();
        let r = run(PoseArgs {
            model: "builtin".into(),
            params: Some(params.clone()),
            expression: vec![],
            out: temp("x.npy"),
        });
        assert!(r.unwrap_err().to_string().contains("pose"));
        std::fs::remove_file(params).ok();
    }
}
