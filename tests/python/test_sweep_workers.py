"""Sweeps on worker processes never hang and change no bit (issue 26).

A study with ``chunk_roads`` larger than a lane group used to hang on ``--workers`` (and on a
``fork``-started ``ProcessPoolExecutor``): the parent's engine thread pools were carried into
the forked children without their threads. Compared with: the serial in-process sweep of the
same study, to the bit (rows and summary); every run that could hang is a subprocess under a
timeout, so a hang fails the test instead of eating the CI budget.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pandas as pd
import pytest
from conftest import tyre_pulls

import damperx as dx

#: The issue's study, held out from the code's design: 3 masses x 3 kp, LMFC, class C at
#: 25 m/s, with chunks of 10 roads (more than a lane group) over 12 roads.
TOML = """
[vehicle]
ms = [1300.0, 1500.0, 1700.0]
[controller]
type = "lmfc"
kp = [16.0, 18.0, 20.0]
[road]
type = "iso8608"
class = "C"
[run]
speed = 25.0
duration = 1.0
n_roads = 12
seed = 5
"""

TIMEOUT = 240


def _run(args: list[str], **kw: object) -> subprocess.CompletedProcess:
    """``args`` in a session of its own: on a timeout (a hang) the whole session, worker
    processes included, is killed and the test fails."""
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kw)  # fmt: skip
    try:
        out, err = proc.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"{' '.join(args[:4])} ... hung for {TIMEOUT} s")
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The reference: the study run serially in this process."""
    import warnings

    path = tmp_path_factory.mktemp("serial") / "study.toml"
    path.write_text(TOML)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dx.ModelValidityWarning)  # the paper car's tyres pull
        return dx.sweep(dx.read_study(path), progress=False)


@pytest.mark.parametrize("chunk", [10, None], ids=["chunk_roads=10", "auto chunks"])
@pytest.mark.parametrize("workers", [1, 2, 4])
def test_cli_workers_equal_the_serial_run(tmp_path, serial, workers, chunk) -> None:
    cfg = tmp_path / "study.toml"
    cfg.write_text(TOML + (f"chunk_roads = {chunk}\n" if chunk else ""))
    store = tmp_path / "store"
    r = _run([sys.executable, "-m", "damperx.cli", "sweep", str(cfg), "--store", str(store),
              "--workers", str(workers)], env=dict(os.environ, DAMPERX_NO_PROGRESS="1"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows, summary = dx.load(store)
    pd.testing.assert_frame_equal(rows, serial.rows, check_exact=True)
    pd.testing.assert_frame_equal(summary, serial.summary, check_exact=True)


#: Run in a fresh interpreter: the parent sweeps serially, then on a process pool of the given
#: start method. Forked workers inherit the parent's memory: for them the parent first uses
#: the engine's thread pools (a serial sweep on two threads and on one), and the pool sweeps
#: with one engine thread per task and with two (the children's own pools).
SCRIPT = textwrap.dedent("""
    import multiprocessing, sys, warnings
    from concurrent.futures import ProcessPoolExecutor
    import pandas as pd
    import damperx as dx

    warnings.simplefilter("ignore", dx.ModelValidityWarning)
    method = sys.argv[1]
    study = dx.read_study(sys.argv[2])
    ref = dx.sweep(study, threads=2, progress=False)
    if method == "fork":
        one = dx.sweep(study, threads=1, progress=False)
        pd.testing.assert_frame_equal(one.rows, ref.rows, check_exact=True)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context(method)) as pool:
        for threads in (None, 2) if method == "fork" else (None,):
            got = dx.sweep(study, executor=pool, threads=threads, progress=False)
            pd.testing.assert_frame_equal(got.rows, ref.rows, check_exact=True)
            pd.testing.assert_frame_equal(got.summary, ref.summary, check_exact=True)
    print("identical")
""")


@tyre_pulls
@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_process_pool_of_each_start_method_equals_the_serial_run(tmp_path, method) -> None:
    if method not in __import__("multiprocessing").get_all_start_methods():
        pytest.skip(f"no {method} on this platform")
    cfg = tmp_path / "study.toml"
    cfg.write_text(TOML + "chunk_roads = 10\n")
    r = _run([sys.executable, "-c", SCRIPT, method, str(cfg)])
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "identical"
