#!/usr/bin/env bash
# Installs damperx with its test tools and runs every test: the Rust engine's unit and
# integration tests, each Criterion bench once (its short variant), the README's sweep on a
# clean install with no extras, the API reference build (warnings are errors), then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
work="$(mktemp -d)"
engine_build=""
trap '[ -z "$engine_build" ] || kill "$engine_build" 2>/dev/null; rm -rf "$work"' EXIT
# The engine's test and bench binaries build while the wheel does: each build spends most of
# its time in one codegen unit on one core, and cargo locks each profile's folder on its own
# (`ci` here, `release` for the wheel), so on two cores the two overlap instead of queueing.
cargo test --profile ci --all-targets --no-run >"$work/engine-build.log" 2>&1 &
engine_build=$!
# One wheel, built once: installed bare into a clean venv, and with the test tools here.
python3 -m pip wheel --quiet --no-deps -w "$work/wheels" .
wheel="$(ls "$work"/wheels/damperx-*.whl)"
python3 -m pip install --quiet --force-reinstall --no-deps "$wheel"
python3 -m pip install --quiet "$wheel[test]"
if ! wait "$engine_build"; then
  engine_build=""
  cat "$work/engine-build.log"
  exit 1
fi
engine_build=""
cargo test --profile ci
cargo test --profile ci --benches
# The README's first command installs `pip install .`, nothing else: its sweep must run there.
python3 -m venv "$work/clean"
"$work/clean/bin/python" -m pip install --quiet "$wheel"
(cd "$work" && "$work/clean/bin/damperx" sweep --example > study.toml \
  && "$work/clean/bin/damperx" sweep study.toml --store results/ --no-progress --show 3)
bash scripts/docs.sh "$work/api"
python3 -m pytest -q
