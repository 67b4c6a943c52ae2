//! The `linkage` command line through the built binary, one test binary for every command (each module
//! tests one command or concern), with the helpers they share.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

mod design;
mod gait;
mod import;
mod linear;
mod linear_loads;
mod numbers;
mod optimize;
mod optimize_out;
mod plot;
mod torque;
mod workspace;

/// The ankle and hip gait files of `data/gait`.
const ANKLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gait/ankle_angles_falisse2019_subject1.csv");
const HIP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gait/hip_angles_falisse2019_subject1.csv");

/// Runs the built `linkage` with `args`.
fn linkage(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_linkage")).args(args).output().expect("run linkage")
}

/// Output bytes as text.
fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A JSON number.
fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The path `name` in folder `dir` of the system's temporary folder, one folder per test process (created;
/// the file is not).
fn scratch_in(dir: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("linkage-cli-{dir}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A file of `contents` in the test target's scratch folder (names are unique across the modules).
fn temp_file(name: &str, contents: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, contents).unwrap();
    path
}
