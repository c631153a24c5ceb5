#!/usr/bin/env bash
# Installs damperx with its test tools and runs every test: the Rust engine's unit and
# integration tests, each Criterion bench once (its short variant), the README's sweep on a
# clean install with no extras, the API reference build (warnings are errors), then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# One release build serves the engine's tests and the wheel: cargo builds the dependencies,
# the engine and every test binary at once (both cores), the tests run, then maturin packs the
# wheel from the same engine (the same profile and features, see rust/Cargo.toml), compiling
# only the binding (pyo3 again, for the interpreter maturin names). After the README's first
# command (`pip install .`, the same in-tree build) the engine is already built and reused.
cargo test --release --workspace --all-targets --no-run
cargo test --release --workspace
cargo test --release --workspace --benches
python3 -m pip wheel --quiet --no-deps -w "$work/wheels" .
wheel="$(ls "$work"/wheels/damperx-*.whl)"
python3 -m pip install --quiet --force-reinstall --no-deps "$wheel"
python3 -m pip install --quiet "$wheel[test]"
# The README's first command installs `pip install .`, nothing else: its sweep must run there.
python3 -m venv "$work/clean"
"$work/clean/bin/python" -m pip install --quiet "$wheel"
(cd "$work" && "$work/clean/bin/damperx" sweep --example > study.toml \
  && "$work/clean/bin/damperx" sweep study.toml --store results/ --no-progress --show 3)
bash scripts/docs.sh "$work/api"
# One worker per core (pytest-xdist): the suite is mostly small batches whose Python side runs
# on one core.
python3 -m pytest -q -n auto
