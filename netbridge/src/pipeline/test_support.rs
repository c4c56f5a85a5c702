//! What the command tests set up alike: a temporary directory per test module, and a camera file
//! in front of the built-in head.

use std::path::{Path, PathBuf};

/// The directory `meshlam-{name}-{process id}` under the system's temporary directory, created.
pub(crate) fn test_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("meshlam-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `dir/cam.json`: a pinhole camera (focal length 300 pixels, principal point `[cx, cy]`,
/// `width x height` pixels) 0.6 in front of the built-in head's face, looking back along -z
/// (OpenCV: `R` flips y and z). Returns its path.
pub(crate) fn front_camera(dir: &Path, [cx, cy]: [u32; 2], [width, height]: [u32; 2]) -> PathBuf {
    let path = dir.join("cam.json");
    std::fs::write(
        &path,
        format!(
            r#"{{"fx": 300, "fy": 300, "cx": {cx}, "cy": {cy}, "width": {width}, "height": {height},
                "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 0, 0.6]}}"#
        ),
    )
    .unwrap();
    path
}
