"""A large metrics-only batch holds its rows once (issue 12, "scale in one call").

What it compares with: the analytic size of the result, ``n_roads x n_metrics x 8`` bytes.
The peak resident memory a fresh process gains during one ``damperx.batch`` call must stay
within 1.5 times that size (the engine writes the rows in place; the numpy array and the
DataFrame take that buffer over without copying): measured 1.19x, the rest being the
per-road divergence slots and presentation columns. Before, each hand-over (per-group rows
to the batch's rows, to a flat buffer, to the DataFrame pandas 3 copies) held two copies at
once, which this bound refuses.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

# Run in a fresh interpreter so ru_maxrss (the process's peak) measures only this batch.
SCRIPT = r"""
import json, resource, sys
import damperx
n = int(sys.argv[1])
kw = dict(car=damperx.Vehicle(ct=2000.0), controller=damperx.PD(),
          road=damperx.SineRoad(amplitude=0.01, wavelength=5.0),
          seed=1, duration=0.005, dt=1e-3, progress=False, threads=2)
damperx.batch(n_roads=64, **kw)  # imports pandas and warms every cache first
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
b = damperx.batch(n_roads=n, **kw)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
numeric = b.metrics.select_dtypes("float64")
print(json.dumps({"gained": (after - before) * 1024, "rows": len(b.metrics),
                  "n_metrics": numeric.shape[1]}))
"""


@pytest.mark.skipif(sys.platform != "linux", reason="ru_maxrss in KiB is Linux's convention")
def test_large_batch_holds_its_rows_once():
    n = 200_000
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(n)], capture_output=True, text=True, check=True
    )
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["rows"] == n
    rows_bytes = n * got["n_metrics"] * 8
    assert got["gained"] < 1.5 * rows_bytes, (
        f"the batch gained {got['gained'] / 2**20:.0f} MiB of peak memory for "
        f"{rows_bytes / 2**20:.0f} MiB of rows"
    )
