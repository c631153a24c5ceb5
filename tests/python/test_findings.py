"""The docs state today's numbers (issue 21).

Compared with:
- every marked number and table in README.md and docs/*.md against docs/findings.json, as
  `scripts/findings.py` renders it (a hand-edited number, or a findings file regenerated
  without re-rendering the docs, fails);
- every finding in docs/findings.json against a fresh computation by today's engine on
  held-out roads (another seed, fewer roads: an independent Monte-Carlo estimate of the same
  expectation). A Monte-Carlo finding fails when the two differ by more than 4 combined
  standard errors, sqrt(se_stated^2 + se_fresh^2) (4 rather than 3: some 150 comparisons run,
  and at 3 one would fail by chance every few runs of a changed engine); an exact finding (a
  single deterministic run, an eigenvalue) when they differ by more than 1e-6 relative.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _findings():
    spec = importlib.util.spec_from_file_location("findings", ROOT / "scripts" / "findings.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["findings"] = mod  # dataclasses resolve their module by name
    spec.loader.exec_module(mod)
    return mod


F = _findings()
STORED = F.load()


def test_every_stated_number_is_the_findings_file():
    assert F.stale(STORED) == [], "run python scripts/findings.py --render"


def test_docs_cite_the_findings():
    """Each document's markers name findings that exist, and the README states some."""
    cited = set()
    for p in F.docs():
        cited |= {m.group(1) for m in F.INLINE.finditer(p.read_text())}
    assert any(c.startswith("random.") for c in cited)
    for c in cited:
        sec, _, key = c.partition(".")
        assert key == "roads" or key in STORED[sec], c
    assert set(STORED) == set(F.SECTIONS)


def test_an_edited_number_is_stale(tmp_path, monkeypatch):
    """A README number edited by 10 % is caught: the docs no longer render from the file."""
    readme = (ROOT / "README.md").read_text()
    key = "random.paper.seat_aw"
    f = STORED["random"]["paper.seat_aw"]
    edited = readme.replace(f"<!--f:{key}-->{f.text()}<!--/f-->",
                            f"<!--f:{key}-->{format(1.1 * f.value, f.fmt)}<!--/f-->")  # fmt: skip
    assert edited != readme
    assert F.render(edited, STORED) != edited


def _agree(stated, fresh) -> str | None:
    if stated.se is None:
        if not math.isclose(fresh.value, stated.value, rel_tol=1e-6, abs_tol=1e-12):
            return f"exact: stated {stated.value!r}, fresh {fresh.value!r}"
        return None
    bound = 4.0 * math.hypot(stated.se, fresh.se)
    if abs(fresh.value - stated.value) > bound:
        return (f"stated {stated.text()}, fresh {fresh.text()} on held-out roads: differ by "
                f"{abs(fresh.value - stated.value):.3g} > 4 combined SE = {bound:.3g}")  # fmt: skip
    return None


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")
@pytest.mark.parametrize("name", list(F.SECTIONS))
def test_findings_hold_on_held_out_roads(name):
    sec = F.SECTIONS[name]
    if name == "lqg":
        pytest.importorskip("control")
    stored = STORED[name]
    fresh = F.compute(name, sec.held_out_roads or None, sec.held_out_seed or None, stored)
    assert set(fresh) == set(stored)
    bad = {k: why for k in stored if stored[k].recheck and (why := _agree(stored[k], fresh[k]))}
    assert not bad, bad
