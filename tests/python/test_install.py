"""Install paths (issue 13): after the README's `pip install .` every documented command works.

Compared with: pyproject.toml itself. The optional extras' packages are made unimportable in a
subprocess (as if only the core dependencies were installed), and the README's sweep example
runs there; scripts/test.sh also runs it on a really clean venv with the wheel alone.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _name(req: str) -> str:
    return re.split(r"[\[<>=!~; ]", req, maxsplit=1)[0].lower()


#: Import names of the distributions that only an extra brings.
_IMPORT_NAME = {"dask": ["dask", "distributed"], "xarray": ["xarray"], "pdoc": ["pdoc"],
                "pytest": ["pytest", "_pytest"], "pytest-xdist": ["xdist"], "mypy": ["mypy"],
                "import-linter": ["importlinter", "grimp"], "control": ["control"],
                "numba": ["numba"], "jax": ["jax"], "jaxlib": ["jaxlib"]}  # fmt: skip


def _extra_only() -> list[str]:
    core = {_name(r) for r in PYPROJECT["project"]["dependencies"]}
    extra = {_name(r) for reqs in PYPROJECT["project"]["optional-dependencies"].values()
             for r in reqs}  # fmt: skip
    out = []
    for dist in sorted(extra - core):
        assert dist in _IMPORT_NAME, f"add the import names of extra-only {dist!r} here"
        out += _IMPORT_NAME[dist]
    return out


BLOCKER = """
import importlib.abc, sys
class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {names!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, _Block())
"""


def test_core_dependencies_cover_sweeps_and_stores() -> None:
    core = {_name(r) for r in PYPROJECT["project"]["dependencies"]}
    assert {"numpy", "pandas", "scipy", "pyarrow", "matplotlib", "tqdm"} <= core
    assert "dask" not in core and "xarray" not in core
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert "dask" in extras and "xarray" in extras and "test" in extras


def test_requires_python_is_what_the_code_runs_on() -> None:
    # the package imports tomllib (3.11+) at import time; the floor must say so
    spec = PYPROJECT["project"]["requires-python"]
    floor = tuple(int(x) for x in re.fullmatch(r">=\s*(\d+)\.(\d+)", spec).groups())
    assert floor >= (3, 11)
    uses_tomllib = any("import tomllib" in p.read_text()
                       for p in (ROOT / "python" / "damperx").glob("*.py"))  # fmt: skip
    assert not uses_tomllib or floor >= (3, 11)
    assert sys.version_info[:2] >= floor


def test_readme_sweep_runs_with_core_dependencies_only(tmp_path) -> None:
    blocked = _extra_only()
    assert "dask" in blocked and "xarray" in blocked
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(BLOCKER.format(names=set(blocked)))
    env = dict(os.environ, PYTHONPATH=str(site), DAMPERX_NO_PROGRESS="1")
    readme = (ROOT / "README.md").read_text()
    console = re.search(r"```console\n(.*?)```", readme, flags=re.S).group(1)
    # the README's sweep commands that need no cluster: --example, then the first sweep
    cmds = [ln[2:].split("#")[0].strip() for ln in console.splitlines() if ln.startswith("$ ")]
    cmds = [c for c in cmds if "--scheduler" not in c and "--workers" not in c]
    assert cmds[0] == "damperx sweep --example > study.toml", cmds
    run = [sys.executable, "-c", "import sys; from damperx.cli import main; sys.exit(main())"]
    out = subprocess.run([*run, "sweep", "--example"], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert out.returncode == 0, out.stderr
    (tmp_path / "study.toml").write_text(out.stdout)
    for c in cmds[1:]:
        args = c.split()[1:]
        r = subprocess.run([*run, *args], env=env, cwd=tmp_path, capture_output=True, text=True,
                           timeout=600)  # fmt: skip
        assert r.returncode == 0, f"{c}: {r.stderr}"
        assert "points x" in r.stdout
    # the blocker really blocks: the sweep ran without dask and xarray importable
    probe = subprocess.run([sys.executable, "-c", "import dask"], env=env, capture_output=True)
    assert probe.returncode != 0
