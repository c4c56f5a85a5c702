//! The `meshlam` binary on hostile use: a closed output pipe ends quietly, absurd counts are
//! refused with a message (exit 1), never a panic (exit 101) or an abort.

use std::process::{Command, Stdio};

fn meshlam() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshlam"))
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("meshlam-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn tetrahedron() -> std::path::PathBuf {
    let p = temp("tet.obj");
    std::fs::write(
        &p,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    p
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
