#!/usr/bin/env bash
# Latency of the C API in one run: the C benchmark (10^6 calls each of linkage_ik, linkage_fk warm and
# linkage_jacobian: median, p99, max, and the mean of one loop), the same work in Rust on the core with each
# call timed alone the same way (capi_alone: the like-for-like reference of the medians), then criterion on
# that work (capi_rust) and on the entry points called from Rust (capi_entry), loop means. Figures:
# docs/performance.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
build="$root/target/capi-cmake"
cmake -S crates/linkage-capi -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --target bench_capi >/dev/null
"$build/bench_capi" "${1:-1000000}"
cargo bench --locked -p linkage-capi --bench capi_alone -- "${1:-1000000}" 2>&1 | grep -v "^ *\(Compiling\|Finished\|Running\)"
cargo bench --locked -p linkage-capi --bench capi -- --noplot 2>&1 | grep -E "^capi_|time:|thrpt:"
