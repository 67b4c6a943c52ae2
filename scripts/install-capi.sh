#!/usr/bin/env bash
# Install the C and C++ API (docs/c-api.md): liblinkage.so and .a, linkage.h, linkage.hpp, the CMake package
# (find_package(linkage) -> linkage::linkage) and linkage.pc under PREFIX (default /usr/local).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="${1:-/usr/local}"
build="$root/target/capi-install"
cmake -S "$root/crates/linkage-capi" -B "$build" -DCMAKE_BUILD_TYPE=Release -DLINKAGE_BUILD_TESTS=OFF \
    -DCMAKE_INSTALL_PREFIX="$prefix" >/dev/null
cmake --build "$build"
cmake --install "$build"
