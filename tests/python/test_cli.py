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


def test_example_is_the_readme_study_and_parses() -> None:
    r = _cli("sweep", "--example")
    assert r.returncode == 0
    import tomllib

    study = damperx.Study(tomllib.loads(r.stdout))
    assert study.n_points > 1
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", readme, flags=re.S)
    assert r.stdout in blocks, "the README's study TOML is not `damperx sweep --example`"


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
