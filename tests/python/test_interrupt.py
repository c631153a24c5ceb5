"""Ctrl-C during a long batch: the engine polls a cancel flag every 256 steps of each lane group
and the binding checks Python's signals every 0.1 s, so SIGINT must end a batch that would run
for a minute within about a second, as a KeyboardInterrupt (compared with the wall clock).

Each child first puts SIGINT back to what a terminal's Ctrl-C meets (Python's handler, the
signal unblocked) and says what it inherited: a pytest worker's children once ran with SIGINT
ignored or blocked on a loaded machine, and finished their batch instead of stopping."""

import signal
import subprocess
import sys
import time

#: Run first in each child: SIGINT as a terminal delivers it, and the inherited state on stderr.
DEFAULT_SIGINT = r"""
import signal, sys
print("inherited SIGINT:", signal.getsignal(signal.SIGINT),
      "blocked" if signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []) else "unblocked",
      file=sys.stderr)
signal.signal(signal.SIGINT, signal.default_int_handler)
signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
"""

SCRIPT = DEFAULT_SIGINT + r"""
import time
import damperx
print("ready", flush=True)
t0 = time.time()
try:
    damperx.batch(damperx.Vehicle(), damperx.LMFC(), damperx.ISO8608Road("C"),
                  n_roads=20000, seed=1, duration=10.0, progress=False)
except KeyboardInterrupt:
    print(f"interrupted after {time.time() - t0:.3f}", flush=True)
    sys.exit(0)
print(f"finished after {time.time() - t0:.3f}", flush=True)
sys.exit(3)
"""


def test_sigint_stops_a_long_batch_within_a_second():
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.0)  # well into a batch that needs ~10 s per 2000 roads
    sent = time.time()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    latency = time.time() - sent
    assert proc.returncode == 0, (out, err)
    assert "interrupted after" in out
    assert latency < 1.5, f"batch took {latency:.2f} s to stop after SIGINT"


STUDY = """
[vehicle]
ms = [1300.0, 1500.0, 1700.0, 1900.0]
csf = 1500.0
csr = 1500.0
ct = 100.0
[road]
type = "iso8608"
class = "C"
[run]
duration = 20.0
n_roads = 32
chunk_roads = 8
"""


def test_ctrl_c_of_a_sweep_on_workers_says_what_is_stored(tmp_path):
    # Ctrl-C of `damperx sweep --workers 2` once its first chunk is stored: the workers ignore
    # the signal (no traceback of theirs), the command exits 130 and says how many chunks its
    # store holds (compared with the chunk files there) and the command that resumes it.
    import os

    import damperx

    (tmp_path / "s.toml").write_text(STUDY)
    rows = tmp_path / "st" / "rows"
    args = ["sweep", "s.toml", "--store", "st", "--workers", "2"]
    cli = DEFAULT_SIGINT + "from damperx.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    proc = subprocess.Popen([sys.executable, "-c", cli, *args], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, DAMPERX_NO_PROGRESS="1"))  # fmt: skip
    t0 = time.time()
    while time.time() - t0 < 120 and not (rows.is_dir() and any(rows.glob("chunk-*.parquet"))):
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    stored = len(list(rows.glob("chunk-*.parquet")))
    assert proc.returncode == 130, (out, err)
    assert 1 <= stored < 16, "the interrupt must land mid-sweep"
    inherited, _, said = err.strip().partition("\n")
    assert inherited.startswith("inherited SIGINT:"), err
    assert said == (
        f"damperx sweep: interrupted: {stored} of 16 chunks ({8 * stored} of 128 runs) are "
        "stored in 'st'; run the same sweep with the same store again to resume (only the "
        f"missing runs are computed) (damperx {' '.join(args)})"
    ), err
    kept, _ = damperx.load(tmp_path / "st", partial=True)
    assert len(kept) == 8 * stored
