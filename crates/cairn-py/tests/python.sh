#!/usr/bin/env bash
# The Python package's checks (`.ci/run` and `cargo xtask ci` run this after `cargo test --workspace`): clippy on
# the bindings, the wheel built and installed into a fresh venv, and its tests with pytest. Needs python3 (3.10 or
# newer) with venv, and the package index for maturin, gymnasium, numpy and pytest.
set -euo pipefail
cd "$(dirname "$0")/../../.."
venv="${CAIRN_PY_VENV:-target/python-venv}"

# The `cairn` binary the trainer's test compares with, built as the test suite builds it (a no-op after it).
cargo test --workspace --no-run --quiet
# The extension, built as maturin builds it, reusing the test build's artifacts (it fails, naming them, if it
# rebuilt any); then clippy on the bindings.
python3 crates/cairn-py/tests/check_features.py
cargo clippy -p cairn-py --features python --all-targets -- -D warnings

rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "maturin>=1.9,<2" "gymnasium==1.4.0" "numpy>=1.24" "pytest>=8"
# `maturin develop` builds the extension in the dev profile into the workspace's target/, where the test build's
# artifacts are (crates/cairn-py/Cargo.toml aligns the features so that burn is not rebuilt).
VIRTUAL_ENV="$PWD/$venv" PATH="$PWD/$venv/bin:$PATH" maturin develop --quiet --manifest-path crates/cairn-py/Cargo.toml
RAYON_NUM_THREADS=1 "$venv/bin/python" -m pytest -q -p no:cacheprovider crates/cairn-py/tests/python \
    --ignore=crates/cairn-py/tests/python/sb3
