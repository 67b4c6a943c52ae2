#!/usr/bin/env bash
# Build the Python module linkage_rs into .venv (created if missing) and run its pytest suite.
#
# Needs only Rust (cargo), python3 with venv/pip, and PyPI. Idempotent: the venv and its packages are
# kept between runs (reinstalled only when the requirement list below changes) and cargo rebuilds only
# what changed. Extra arguments go to pytest, e.g. `scripts/test-python.sh -k ik -x`.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

venv="$root/.venv"
requirements=("maturin>=1.9.4,<2" "numpy>=1.21" "scipy" "pytest" "mujoco>=3.2" "dask[distributed]")

if [[ ! -x "$venv/bin/python" ]]; then
    echo "test-python: creating $venv"
    python3 -m venv "$venv"
fi

stamp="$venv/.linkage-rs-requirements"
if [[ ! -f "$stamp" || "$(cat "$stamp")" != "${requirements[*]}" ]]; then
    echo "test-python: installing ${requirements[*]}"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${requirements[@]}"
    printf '%s' "${requirements[*]}" > "$stamp"
fi

echo "test-python: building linkage_rs (release) into $venv"
export VIRTUAL_ENV="$venv"
export PATH="$venv/bin:$PATH"
"$venv/bin/maturin" develop --release --quiet -m python/Cargo.toml

"$venv/bin/python" -m pytest python/tests -q "$@"
