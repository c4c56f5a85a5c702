//! Shared helpers for the integration, property and oracle tests of the workspace.
//!
//! Keep this small: one function per need, each documented. Locating fixtures is the main job:
//! committed fixtures live in `tests/fixtures/<set>/`, and `.ci/run` points the same tests at
//! freshly generated ones through an environment variable.
//!
//! ```
//! let dir = meshlam_tests::fixture_dir("topology", "MESHLAM_ORACLE_DIR");
//! assert!(dir.ends_with("topology") || std::env::var_os("MESHLAM_ORACLE_DIR").is_some());
//! ```
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

/// The root of the repository (the parent of the `tests` crate).
///
/// ```
/// assert!(meshlam_tests::repo_root().join("Cargo.toml").is_file());
/// ```
pub fn repo_root() -> PathBuf {
    let tests_crate = Path::new(env!("CARGO_MANIFEST_DIR"));
    tests_crate.parent().unwrap_or(tests_crate).to_path_buf()
}

/// The directory of the fixture set `set`: `$env_var` when that variable is set and not
/// empty, else `tests/fixtures/<set>` in this repository.
///
/// ```
/// let dir = meshlam_tests::fixture_dir("no-such-set", "MESHLAM_TESTS_UNSET_VARIABLE");
/// assert!(dir.ends_with("tests/fixtures/no-such-set"));
/// ```
pub fn fixture_dir(set: &str, env_var: &str) -> PathBuf {
    match std::env::var_os(env_var) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => repo_root().join("tests").join("fixtures").join(set),
    }
}

/// The files directly in `dir` whose names end with `suffix`, sorted by name.
///
/// Returns an error naming `dir` when it cannot be read.
///
/// ```
/// let root = meshlam_tests::repo_root();
/// let tomls = meshlam_tests::files_with_suffix(&root, "Cargo.toml").unwrap();
/// assert_eq!(tomls, vec![root.join("Cargo.toml")]);
/// ```
pub fn files_with_suffix(dir: &Path, suffix: &str) -> Result<Vec<PathBuf>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
        let matches = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(suffix));
        if matches && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}
