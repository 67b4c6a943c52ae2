#!/usr/bin/env bash
# Build the C API package (crates/linkage-capi) with CMake and run its ctest suite: the C and C++ tests, the
# static library, the 1 kHz loop and a program built against the installed package. Installs cmake with
# apt-get when it is missing and this runs as root; else says what to install. The Rust library comes from
# cargo's release build in target/ (shared with `cargo test --workspace --release`).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if ! command -v cmake >/dev/null; then
    if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
        echo "test-capi: installing cmake"
        apt-get install -y -qq cmake >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq cmake >/dev/null; }
    else
        echo "test-capi: cmake not found: install cmake (>= 3.20) and a C/C++ compiler" >&2
        exit 1
    fi
fi
build="$root/target/capi-cmake"
cmake -S crates/linkage-capi -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)"
ctest --test-dir "$build" --output-on-failure
