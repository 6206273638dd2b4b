//! Helpers of the cross-crate end-to-end tests in `tests/tests/`: where the built binaries are,
//! and where the shared spec files live.

use std::path::{Path, PathBuf};

/// Path of a workspace binary (`redres`, `redres-agent`, `redres-rig-sim`) built in the same
/// target directory as this test (`cargo build --workspace --bins` runs before the tests in CI),
/// or the path in `REDRES_BIN` for `redres`.
pub fn binary(name: &str) -> PathBuf {
    if name == "redres" {
        if let Ok(p) = std::env::var("REDRES_BIN") {
            return PathBuf::from(p);
        }
    }
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>");
    let p = dir.join(name);
    assert!(
        p.exists(),
        "{} not built: run `cargo build --workspace --bins` first (the README's test command does)",
        p.display()
    );
    p
}

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The default robot and task files (copies of the shared spec, kept in `model/data/`).
pub fn default_files() -> (PathBuf, PathBuf) {
    let d = repo_root().join("model/data");
    (d.join("robot.default.json"), d.join("task.default.json"))
}
