#!/usr/bin/env bash
# The one test command: formatting and clippy (which type-checks every target, the benches included), every
# Rust test (unit, integration, doc) of the workspace, the C and C++ package with its ctest suite, then the Python module built into .venv and its pytest suite. Needs only Rust (cargo),
# python3 with venv/pip, a C/C++ compiler and cmake (installed with apt-get when missing, as root); crates and
# Python packages come from their registries on first use.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

command -v cargo >/dev/null || { echo "test.sh: cargo not found: install Rust (https://rustup.rs)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "test.sh: python3 not found" >&2; exit 1; }

echo "== Rust: cargo fmt --check"
cargo fmt --all --check
echo "== Rust: cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== Rust: the kinematics core alone (linkage-core without its files layer, serde or rayon)"
cargo clippy -p linkage-core --no-default-features --locked -- -D warnings
# Tests in the release profile: the Python module is built in it too, so the two share one build of the crates
# (and the slow tests run optimised). The benches are not built here: clippy above has checked them, and
# building them costs CI a minute and a half.
echo "== Rust: cargo test --workspace --release"
cargo test --workspace --release --locked
echo "== C and C++: crates/linkage-capi (cmake, ctest)"
bash scripts/test-capi.sh
echo "== Python: linkage_rs"
bash scripts/test-python.sh
