//! The `meshlam` binary on hostile use: a closed output pipe ends quietly, absurd counts are
//! refused with a message (exit 1), never a panic (exit 101) or an abort.

use std::process::{Command, Stdio};

fn meshlam() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshlam"))
}

/// A directory removed with everything in it when dropped.
struct TempDir(std::path::PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

thread_local! {
    /// The temporary directory of the test running on this thread (each test has its own
    /// thread), removed when the test ends, passed or failed.
    static TEST_DIR: TempDir = {
        static DIRS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = DIRS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("meshlam-hostile-{}-{k}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    };
}

fn temp(name: &str) -> std::path::PathBuf {
    TEST_DIR.with(|d| d.0.join(name))
}

/// Writes `text` to the temporary file `name` and returns its path.
fn write_temp(name: &str, text: &str) -> std::path::PathBuf {
    let p = temp(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A closed tetrahedron, in a file of its own per call (tests run in parallel).
fn tetrahedron() -> std::path::PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    write_temp(
        &format!("tet{k}.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
}

/// Runs `args` and returns (exit code, stderr).
fn run(args: &[&str]) -> (i32, String) {
    let out = meshlam().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_closed_output_pipe_ends_quietly() {
    let obj = tetrahedron();
    // A pipe whose reading end is closed before the command starts: every write fails (EPIPE).
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = meshlam()
        .args(["inspect", "--json"])
        .arg(&obj)
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn absurd_counts_are_refused_with_a_message() {
    let obj = tetrahedron();
    let obj = obj.to_str().unwrap();
    let (code, err) = run(&["bench", "build", obj, "--repeat", "18446744073709551615"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--repeat") && err.contains("exceeds"), "{err}");
    let out = temp("r.obj");
    let (code, err) = run(&[
        "remesh",
        obj,
        out.to_str().unwrap(),
        "--target-edge",
        "0.5",
        "--iterations",
        "4294967296",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("--iterations") && err.contains("exceeds"),
        "{err}"
    );
    let (code, err) = run(&[
        "rerig",
        "builtin",
        "--iterations",
        "18446744073709551615",
        "--out",
        temp("rig.npz").to_str().unwrap(),
        "--offsets",
        write_zero_offsets().to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("--iterations") && err.contains("exceeds"),
        "{err}"
    );
}

fn write_zero_offsets() -> std::path::PathBuf {
    let n = rig::procedural::builtin_head().n_vertices();
    let p = temp("zero.npy");
    let a = netbridge::tensor::Array::from_vec(&[n, 3], vec![0.0f32; 3 * n]).unwrap();
    netbridge::tensor::write_npy(&p, &a).unwrap();
    p
}

/// An `n x n` grid of `2 n^2` faces with spacing `scale` in the plane z = 0: positions and
/// 1-based OBJ face indices.
fn grid(scale: f64, n: usize) -> (Vec<[f64; 3]>, Vec<[i64; 3]>) {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            v.push([i as f64 * scale, j as f64 * scale, 0.0]);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = (j * (n + 1) + i + 1) as i64;
            let b = a + 1;
            let c = a + n as i64 + 1;
            f.push([a, b, c + 1]);
            f.push([a, c + 1, c]);
        }
    }
    (v, f)
}

/// A 2 x 2 grid of 8 faces with spacing `s`, as an OBJ file.
fn grid_obj(name: &str, s: f64) -> std::path::PathBuf {
    let (v, f) = grid(s, 2);
    let mut text = String::new();
    for p in &v {
        text += &format!("v {:e} {:e} 0\n", p[0], p[1]);
    }
    for t in &f {
        text += &format!("f {} {} {}\n", t[0], t[1], t[2]);
    }
    write_temp(name, &text)
}

#[test]
fn coordinates_past_the_supported_range_are_refused_naming_file_and_vertex() {
    // 1e154 made `closest` and `remesh` panic inside the f32 tree, `correct` return its input
    // unchanged with exit 0; 1e308 gave `inf` coordinates.
    let points = temp("q.npy");
    let q = netbridge::tensor::Array::from_vec(&[1, 3], vec![0.5f64, 0.5, 1.0]).unwrap();
    netbridge::tensor::write_npy(&points, &q).unwrap();
    for s in [1e154, 1e39, 2.5e307] {
        let obj = grid_obj(&format!("far{s:e}.obj"), s);
        let obj = obj.to_str().unwrap();
        let out = temp("far-out.obj");
        let out = out.to_str().unwrap();
        let target = format!("{:e}", s / 3.0);
        for args in [
            vec!["correct", obj, out, "--max-edge", &target],
            vec!["remesh", obj, out, "--target-edge", &target],
            vec![
                "closest",
                obj,
                "--points",
                points.to_str().unwrap(),
                "--out",
                temp("c.npz").to_str().unwrap(),
            ],
            vec!["repair", obj, out],
        ] {
            let (code, err) = run(&args);
            assert_eq!(code, 1, "{args:?}: {err}");
            assert!(
                err.contains(obj) && err.contains("vertex 1") && err.contains("supported range"),
                "{args:?}: {err}"
            );
        }
        let o = meshlam().args(["inspect", obj]).output().unwrap();
        assert_eq!(o.status.code(), Some(0));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("8 vertices outside the supported coordinate range"),
            "{text}"
        );
    }
    // Just inside the range the commands run.
    let obj = grid_obj("edge.obj", 2f64.powi(99));
    let (code, err) = run(&[
        "correct",
        obj.to_str().unwrap(),
        temp("edge-out.obj").to_str().unwrap(),
        "--max-edge",
        "1e30",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn messages_name_the_file_the_line_and_the_flag() {
    let obj = write_temp("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    let (code, err) = run(&[
        "operator",
        obj.to_str().unwrap(),
        "--kind",
        "cotan",
        "--out",
        temp("l.npz").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("zero.obj: line 4") && err.contains("OBJ indices start at 1"),
        "{err}"
    );
    let bad = write_temp("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    let (code, err) = run(&["bench", "build", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.obj: line 4"), "{err}");
    // A model path that is a directory.
    let dir = temp("model.npz");
    std::fs::create_dir_all(&dir).unwrap();
    let (code, err) = run(&[
        "pose",
        dir.to_str().unwrap(),
        "--out",
        temp("x.npy").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("model.npz: is a directory") && !err.contains("os error 22"),
        "{err}"
    );
    // A float array given to --lock names the flag and the file.
    let lock = temp("lock.npy");
    let a = netbridge::tensor::Array::from_vec(&[2], vec![0.0f64, 1.0]).unwrap();
    netbridge::tensor::write_npy(&lock, &a).unwrap();
    let (code, err) = run(&[
        "correct",
        tetrahedron().to_str().unwrap(),
        temp("t-out.obj").to_str().unwrap(),
        "--max-edge",
        "0.5",
        "--lock",
        lock.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("--lock") && err.contains("lock.npy"), "{err}");
    // A full disk names the output file and prints nothing else.
    if std::path::Path::new("/dev/full").exists() {
        let points = temp("q1.npy");
        let q = netbridge::tensor::Array::from_vec(&[1, 3], vec![0.1f64, 0.2, 0.3]).unwrap();
        netbridge::tensor::write_npy(&points, &q).unwrap();
        let (code, err) = run(&[
            "closest",
            tetrahedron().to_str().unwrap(),
            "--points",
            points.to_str().unwrap(),
            "--out",
            "/dev/full",
        ]);
        assert_eq!(code, 1);
        assert_eq!(
            err.trim(),
            "meshlam: error: /dev/full: No space left on device (os error 28)"
        );
    }
}

#[test]
fn a_repair_that_leaves_no_face_is_an_error_not_an_empty_output() {
    // Four collinear points as a tetrahedron: every face is degenerate and dropped.
    let obj = write_temp(
        "collinear.obj",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n",
    );
    let empty = write_temp("empty.obj", "");
    let out = temp("collinear-out.obj");
    let _ = std::fs::remove_file(&out);
    for (input, want) in [
        (
            &obj,
            "no face is left to work on: the import repair dropped all 4",
        ),
        (&empty, "the mesh has no faces"),
    ] {
        for args in [
            vec!["correct", "--max-edge", "0.003"],
            vec!["remesh", "--target-edge", "0.1"],
        ] {
            let mut args = args.clone();
            args.extend([input.to_str().unwrap(), out.to_str().unwrap()]);
            let (code, err) = run(&args);
            assert_eq!(code, 1, "{args:?}: {err}");
            assert!(err.contains(want), "{args:?}: {err}");
            assert!(!out.exists());
        }
    }
}

#[test]
fn outputs_past_the_estimate_or_the_resolution_are_refused_up_front() {
    let quad = write_temp(
        "quad.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
    );
    let quad = quad.to_str().unwrap();
    let out = temp("budget-out.obj");
    let out = out.to_str().unwrap();
    // 4.6e8 estimated faces: refused with the estimate, the memory and the flag.
    let (code, err) = run(&["correct", quad, out, "--max-edge", "1e-4"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("4.620e8 faces")
            && err.contains("GB of memory")
            && err.contains("--max-faces"),
        "{err}"
    );
    let (code, err) = run(&[
        "remesh",
        quad,
        out,
        "--target-edge",
        "0.01",
        "--max-faces",
        "100",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("more than the limit of 100 faces"), "{err}");
    // A triangle at 1e15 (coordinates 0.125 apart) cannot be split to 0.01.
    let far = write_temp(
        "shifted.obj",
        "v 1e15 0 0\nv 1000000000000001 0 0\nv 1e15 1 0\nf 1 2 3\n",
    );
    let far = far.to_str().unwrap();
    for args in [
        ["correct", far, out, "--max-edge", "0.01"],
        ["remesh", far, out, "--target-edge", "0.01"],
    ] {
        let (code, err) = run(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("below the resolution"), "{args:?}: {err}");
    }
    // A needle of aspect ratio 1e8 is stopped as a runaway instead of filling the memory.
    let needle = write_temp("needle.obj", "v 0 0 0\nv 1 0 0\nv 0.5 1e-8 0\nf 1 2 3\n");
    let (code, err) = run(&[
        "remesh",
        needle.to_str().unwrap(),
        out,
        "--target-edge",
        "6.7e-4",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("degenerate for this target length"), "{err}");
}

/// Draws for the hostile meshes: the shared [`SplitMix64`](meshcore::random::SplitMix64) stream.
struct Draws(meshcore::random::SplitMix64);

impl Draws {
    fn below(&mut self, n: u64) -> u64 {
        self.0.next_u64() % n
    }
    fn unit(&mut self) -> f64 {
        self.0.uniform()
    }
}

/// Hostile mesh `k` as OBJ text, and a length of the order of its edges: class `k % 8` is a
/// soup with bad indices, a non-manifold fan, NaN and infinite coordinates, coordinates far
/// past the supported range, a grid at 1e-160, CR line endings, duplicated and flipped faces,
/// or collinear points.
fn hostile_mesh(k: u64) -> (String, f64) {
    let mut r = Draws(meshcore::random::SplitMix64::new(k + 1));
    let (mut v, mut f, len) = match k % 8 {
        0 => {
            let n = 3 + r.below(20) as usize;
            let v: Vec<[f64; 3]> = (0..n).map(|_| [r.unit(), r.unit(), r.unit()]).collect();
            let f = (0..2 * n)
                .map(|_| [0; 3].map(|_| r.below(n as u64 + 3) as i64 - 1))
                .collect();
            (v, f, 0.3)
        }
        1 => {
            let mut v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
            let mut f = Vec::new();
            for i in 0..3 + r.below(5) {
                let a = i as f64 * 0.9;
                v.push([0.5, a.cos(), a.sin()]);
                f.push([1, 2, v.len() as i64]);
            }
            (v, f, 0.4)
        }
        2 => {
            let (mut v, f) = grid(1.0, 3);
            let i = r.below(v.len() as u64) as usize;
            v[i][1] = f64::NAN;
            let n = v.len();
            v[(i + 5) % n][2] = f64::INFINITY;
            (v, f, 0.5)
        }
        3 => {
            let (mut v, f) = grid(1.0, 2);
            v[r.below(9) as usize][0] = 1e40;
            (v, f, 0.5)
        }
        4 => {
            let (v, f) = grid(1e-160, 2);
            (v, f, 0.5e-160)
        }
        6 => {
            let (v, mut f) = grid(1.0, 2);
            f.push(f[0]);
            let g = f[3];
            f.push([g[0], g[2], g[1]]);
            (v, f, 0.5)
        }
        7 => {
            let v = (0..5).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
            (v, vec![[1, 2, 3], [1, 3, 4], [2, 4, 5], [1, 5, 2]], 0.5)
        }
        _ => {
            let (v, f) = grid(0.5, 3);
            (v, f, 0.2)
        }
    };
    if k.is_multiple_of(3) && !f.is_empty() {
        // One more face naming vertex 0 (invalid in OBJ).
        f.push([0, 1, 2]);
    }
    if k.is_multiple_of(5) {
        v.push([0.25, 0.25, 0.25]); // unreferenced
    }
    let end = if k % 8 == 5 { "\r" } else { "\n" };
    let mut text = String::new();
    for p in &v {
        text += &format!("v {} {} {}{end}", p[0], p[1], p[2]);
    }
    for t in &f {
        text += &format!("f {} {} {}{end}", t[0], t[1], t[2]);
    }
    (text, len)
}

/// Runs `args`, killing it after `limit` (a hang is a failure); returns (exit code, stderr).
fn run_bounded(args: &[String], limit: std::time::Duration) -> (i32, String) {
    let mut child = meshlam()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("{args:?} still running after {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

#[test]
fn every_subcommand_on_hostile_meshes_succeeds_validly_or_fails_with_a_message() {
    let points = temp("hostile-q.npy");
    let q = netbridge::tensor::Array::from_vec(&[2, 3], vec![0.1f64, 0.2, 0.3, 5.0, -1.0, 2.0])
        .unwrap();
    netbridge::tensor::write_npy(&points, &q).unwrap();
    let limit = std::time::Duration::from_secs(60);
    let (mut ok, mut refused) = (0, 0);
    for k in 0..24u64 {
        let (text, len) = hostile_mesh(k);
        let input = write_temp(&format!("hostile{k}.obj"), &text);
        let out = temp(&format!("hostile{k}-out.obj"));
        let s = |x: &std::path::Path| x.to_str().unwrap().to_string();
        let len = format!("{len:e}");
        let commands: Vec<(bool, Vec<String>)> = vec![
            (false, vec!["inspect".into(), s(&input)]),
            (true, vec!["repair".into(), s(&input), s(&out)]),
            (
                true,
                vec![
                    "correct".into(),
                    s(&input),
                    s(&out),
                    "--max-edge".into(),
                    len.clone(),
                ],
            ),
            (
                true,
                vec![
                    "remesh".into(),
                    s(&input),
                    s(&out),
                    "--target-edge".into(),
                    len.clone(),
                ],
            ),
            (
                false,
                vec![
                    "closest".into(),
                    s(&input),
                    "--points".into(),
                    s(&points),
                    "--out".into(),
                    s(&temp("hq.npz")),
                ],
            ),
            (
                false,
                vec![
                    "operator".into(),
                    s(&input),
                    "--kind".into(),
                    "cotan".into(),
                    "--out".into(),
                    s(&temp("hl.npz")),
                ],
            ),
        ];
        for (writes_mesh, args) in commands {
            let _ = std::fs::remove_file(&out);
            let (code, err) = run_bounded(&args, limit);
            assert!(!err.contains("panicked"), "{k} {args:?}: {err}");
            match code {
                0 => {
                    ok += 1;
                    if writes_mesh {
                        // The written mesh is valid: a strict import accepts it.
                        let data = meshcore::import::read_obj(&out).unwrap();
                        meshcore::import::obj_to_mesh(
                            &data,
                            meshcore::import::ImportMode::Strict,
                            &meshcore::import::ImportOptions::default(),
                        )
                        .unwrap_or_else(|e| panic!("{k} {args:?}: output refused: {e}"));
                    }
                }
                1 => {
                    refused += 1;
                    assert!(err.starts_with("meshlam: error: "), "{k} {args:?}: {err}");
                    assert_eq!(err.trim_end().lines().count(), 1, "{k} {args:?}: {err}");
                }
                c => panic!("{k} {args:?}: exit {c}: {err}"),
            }
        }
    }
    // Both outcomes occur: the generator is hostile, not hopeless.
    assert!(ok > 20 && refused > 20, "{ok} succeeded, {refused} refused");
}

#[test]
fn inspect_text_lists_nan_texture_coordinates_and_does_not_call_the_mesh_clean() {
    let obj = write_temp(
        "nan-uv.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt nan 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    );
    let out = meshlam().arg("inspect").arg(&obj).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("1 non-finite texture coordinates") && !text.contains("defects: none"),
        "{text}"
    );
}

#[test]
fn inspect_and_repair_take_a_relative_or_an_absolute_area_tolerance() {
    // Face 0 is flat up to rounding (a vertex on edge 0-1), face 1 a plain one.
    let obj = write_temp(
        "flat.obj",
        "v 0.1 0.2 0.3\nv 0.3 0.5 0.7\nv 0.2 0.35 0.5\nv 0 0 1\nf 1 2 3\nf 2 1 4\n",
    );
    let inspect = |extra: &[&str]| {
        let out = meshlam()
            .arg("inspect")
            .arg(&obj)
            .arg("--json")
            .args(extra)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["degenerate_faces"].as_u64().unwrap()
    };
    assert_eq!(inspect(&[]), 1);
    assert_eq!(inspect(&["--area-tolerance", "0"]), 0);
    assert_eq!(inspect(&["--relative-area-tolerance", "0"]), 0);
    // No triangle has a ratio above sqrt(3) / 4 (the equilateral one).
    assert_eq!(inspect(&["--relative-area-tolerance", "0.44"]), 2);
    let (code, err) = run(&[
        "inspect",
        obj.to_str().unwrap(),
        "--area-tolerance",
        "0",
        "--relative-area-tolerance",
        "1e-3",
    ]);
    assert_eq!(code, 2, "{err}");
    // The default repair drops the flat face and says so.
    let out = meshlam()
        .arg("repair")
        .arg(&obj)
        .arg(temp("flat-out.obj"))
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["after"]["faces"], 1, "{v}");
}
