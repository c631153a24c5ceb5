"""The command line behaves like the tools people know (issue 13): --version, help without
arguments, --example, a --help that lists every study key, one-line errors with exit status 2.

Compared with: the package's own metadata (version), the study parser's key tables (help),
the README's TOML block (example), and the error contract stated in damperx.cli.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import damperx
import damperx.study.schema

sweep_mod = damperx.study.schema

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args: str, cwd: Path | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    e = dict(os.environ, DAMPERX_NO_PROGRESS="1", **(env or {}))
    return subprocess.run([sys.executable, "-m", "damperx.cli", *args], capture_output=True,
                          text=True, cwd=cwd, env=e, timeout=300)  # fmt: skip


def test_version_matches_the_package() -> None:
    r = _cli("--version")
    assert r.returncode == 0
    assert r.stdout.strip() == f"damperx {damperx.__version__}"


def test_no_arguments_prints_help_and_writes_nothing(tmp_path) -> None:
    r = _cli(cwd=tmp_path)
    assert r.returncode == 0
    assert "usage: damperx" in r.stdout and "reproduce" in r.stdout and "sweep" in r.stdout
    assert list(tmp_path.iterdir()) == []  # it used to run `reproduce` and write files


def test_sweep_help_lists_every_section_and_key() -> None:
    r = _cli("sweep", "--help")
    assert r.returncode == 0
    text = r.stdout
    for sec in ("vehicle", "controller", "road", "run", "actuator", "sensor_noise", "sample"):
        assert f"[{sec}]" in text, sec
    keys = (list(sweep_mod._VEHICLE_KEYS) + list(sweep_mod._RUN_AXES)
            + list(sweep_mod._RUN_SCALARS) + list(sweep_mod._ACTUATOR_KEYS)
            + list(sweep_mod._NOISE_KEYS) + list(sweep_mod._SAMPLE_KEYS)
            + [k for f in sweep_mod._ROAD_TYPES.values() for k in f]
            + [k for f in sweep_mod._CONTROLLER_TYPES.values() for k in f])  # fmt: skip
    for k in keys:
        assert re.search(rf"\b{k}\b", text), k
    for kind in list(sweep_mod._ROAD_TYPES) + list(sweep_mod._CONTROLLER_TYPES) + list(
        sweep_mod.SAMPLERS
    ):
        assert kind in text, kind
    assert "ms (kg)" in text and "speed (m/s)" in text  # units come with the keys
    # issue 26: linked axes, refused points, growing stores, local workers
    for words in ("zip = [[", "on_refused", '"record" | "error"', "A store grows", "--workers N",
                  "forkserver"):  # fmt: skip
        assert words in " ".join(text.split()), words


def test_example_is_the_readme_study_and_parses() -> None:
    r = _cli("sweep", "--example")
    assert r.returncode == 0
    import tomllib

    study = damperx.Study(tomllib.loads(r.stdout))
    assert study.n_points > 1
    studies = (ROOT / "docs" / "studies.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", studies, flags=re.S)
    assert r.stdout in blocks, "docs/studies.md's study TOML is not `damperx sweep --example`"


@pytest.mark.parametrize(
    "args, pattern",
    [
        (["sweep", "missing.toml", "--store", "s"], r"No such file"),
        (["sweep", "bad.toml", "--store", "s"], r"run\.speed"),
        (["sweep"], r"give a study TOML and --store"),
        (["optimize", "bad.toml"], r"run\.speed"),
        (["reproduce", "--out", "file.txt"], r"."),  # an OSError from matplotlib/os
    ],
)
def test_errors_are_one_line_exit_2(tmp_path, args, pattern) -> None:
    (tmp_path / "bad.toml").write_text('[run]\nn_roads = 2\nspeed = "fast"\n')
    (tmp_path / "file.txt").write_text("a file where a folder is expected\n")
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"damperx {args[0]}: error: ")
    assert "Traceback" not in r.stderr and re.search(pattern, lines[0])


def test_foreign_exception_is_one_line_with_its_type(tmp_path) -> None:
    # an exception that is not damperx's (here a RuntimeError with a two-line message, raised
    # by the command) is still one line, naming its type
    code = ("import sys, damperx.cli as c\n"
            "def boom(args):\n    raise RuntimeError('first line\\nsecond line')\n"
            "c._reproduce = boom\n"
            "sys.exit(c.main(['reproduce']))\n")  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip() == "damperx reproduce: error: RuntimeError: first line second line"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, DAMPERX_TRACEBACK="1"))  # fmt: skip
    assert "Traceback" in r.stderr


def test_scheduler_without_dask_names_the_extra(tmp_path) -> None:
    # dask made unimportable: the error names the pip extra that brings it
    (tmp_path / "study.toml").write_text("[run]\nn_roads = 1\nduration = 0.5\n")
    block = tmp_path / "block"
    block.mkdir()
    (block / "sitecustomize.py").write_text(BLOCKER.format(names=("dask", "distributed")))
    r = _cli("sweep", "study.toml", "--store", "s", "--scheduler", "tcp://127.0.0.1:1",
             cwd=tmp_path, env={"PYTHONPATH": str(block)})  # fmt: skip
    assert r.returncode == 2
    assert "pip install 'damperx[dask]'" in r.stderr and len(r.stderr.strip().splitlines()) == 1


#: A sitecustomize that makes the named top-level packages unimportable, as if not installed.
BLOCKER = '''
import importlib.abc, sys
class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {names!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None
sys.meta_path.insert(0, _Block())
'''


STUDY = """
[controller]
type = "pd"
kp = [20.0, 120.0]
[actuator]
bandwidth = 2.0
[road]
type = "iso8608"
class = "D"
[run]
duration = 1.0
n_roads = 2
"""


def test_sweep_reports_refused_points_and_warns_without_source_location(tmp_path) -> None:
    # compares with: the study's own refusal (kp = 120 behind a 2 Hz actuator lag makes the
    # heave loop grow; test_sweep_studies checks the edge against an independent model) and
    # the warning of the same rows (the paper car's linear tyres pull on class D), which the
    # command line prints as one line, without a file:line
    (tmp_path / "s.toml").write_text(STUDY)
    r = _cli("sweep", "s.toml", "--store", "st", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "1 of 2 points refused by the engine" in r.stdout
    assert "UnstableDesignError (controller)" in r.stdout
    warn = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert warn and all(ln.startswith("damperx sweep: warning: ") for ln in warn), r.stderr
    assert any("ModelValidityWarning: the linear tyre pulls" in ln for ln in warn)
    assert ".py:" not in r.stderr and "warnings.warn" not in r.stderr
    study = damperx.read_study(tmp_path / "s.toml")
    assert list(study.refused) == [1]


def test_interrupted_sweep_says_what_is_stored_and_how_to_resume(tmp_path, monkeypatch, capsys):
    # compares with: the store's chunk files after the interrupt, and the finished sweep of
    # the resumed command against an uninterrupted one (bit for bit)
    import pandas as pd

    import damperx.cli as cli
    from damperx.study import driver

    (tmp_path / "s.toml").write_text(
        "[vehicle]\nms = [1300.0, 1500.0, 1700.0]\ncsf = 1500.0\ncsr = 1500.0\nct = 100.0\n"
        "[road]\ntype = 'sine'\namplitude = 0.01\n"
        "[run]\nn_roads = 4\nduration = 0.5\nchunk_roads = 2\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("DAMPERX_NO_PROGRESS", "1")
    real = driver.run_chunk
    calls = []

    def interrupted_at_the_fourth(task):
        calls.append(task["chunk"])
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(driver, "run_chunk", interrupted_at_the_fourth)
    assert cli.main(["sweep", "s.toml", "--store", "st"]) == 130
    err = capsys.readouterr().err.strip()
    stored = sorted((tmp_path / "st" / "rows").glob("chunk-*.parquet"))
    assert len(stored) == 3
    assert err == ("damperx sweep: interrupted: 3 of 6 chunks (6 of 12 runs) are stored in "
                   "'st'; run the same sweep with the same store again to resume (only the "
                   "missing runs are computed) (damperx sweep s.toml --store st)"), err
    monkeypatch.setattr(driver, "run_chunk", real)
    assert cli.main(["sweep", "s.toml", "--store", "st"]) == 0
    assert "computed 3 of 6 chunks (3 were stored), 6 of 12 runs" in capsys.readouterr().out
    rows, _ = damperx.load(tmp_path / "st")
    clean = damperx.sweep(damperx.read_study(tmp_path / "s.toml"), progress=False)
    pd.testing.assert_frame_equal(rows, clean.rows, check_exact=True)
