"""Docs that run (issue 13): every Python block of the README and of every page under docs/,
executed in order, one namespace per document, from a scratch folder (with the README's
`damperx sweep --example > study.toml`
done first, as its console block says). Compared with: the README itself; a block that
raises, or warns (warnings are errors here), fails this test.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _blocks(doc: str = "README.md") -> list[tuple[int, str]]:
    text = (ROOT / doc).read_text()
    out = []
    for m in re.finditer(r"```python\n(.*?)```", text, flags=re.S):
        out.append((text[: m.start()].count("\n") + 2, m.group(1)))
    return out


DOCS = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]


def test_readme_has_python_blocks() -> None:
    assert len(_blocks()) >= 1
    assert sum(len(_blocks(d)) for d in DOCS) >= 18


# The README drives the paper's car, whose linear tyres pull on its sine and random roads and
# whose warp mode outlives a saturated batch's window: those two warnings are the README's own
# findings (said where they arise), every other warning fails.
@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")
@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")
def test_every_python_block_of_the_readme_runs(tmp_path, monkeypatch) -> None:
    pytest.importorskip("xarray")
    pytest.importorskip("dask.distributed")
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("DAMPERX_NO_PROGRESS", "1")
    (tmp_path / "docs").symlink_to(ROOT / "docs")
    example = subprocess.run([sys.executable, "-m", "damperx.cli", "sweep", "--example"],
                             capture_output=True, text=True, timeout=60,
                             env=dict(os.environ))  # fmt: skip
    assert example.returncode == 0, example.stderr
    (tmp_path / "study.toml").write_text(example.stdout)
    for doc in DOCS:
        ns: dict = {"__name__": "readme"}
        for line, code in _blocks(doc):
            try:
                exec(compile(code, f"{doc}:{line}", "exec"), ns)
            except Exception as e:  # noqa: BLE001 - name the block that failed
                raise AssertionError(f"{doc} block at line {line} failed: {e!r}") from e
