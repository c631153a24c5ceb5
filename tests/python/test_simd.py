"""Runtime SIMD dispatch from Python (issue 12): `damperx.build_info()` and `DAMPERX_SIMD`.

What the tests compare with: each forced path's batch against the one-road scalar kernel
(`lanes=1`, plain f64 arithmetic, the same on every path) in a fresh process, bit for bit; the
path each process reports against the one it was forced onto; and the CPU's feature flags as
the engine detects them (the baseline path always exists).
"""

import os
import subprocess
import sys

import pytest

import damperx

# A fresh interpreter per path: the path is read once per process from the environment.
_CHILD = r"""
import hashlib, json, warnings
import numpy as np
import damperx
warnings.simplefilter("ignore")
car = damperx.Vehicle()
road = damperx.ISO8608Road("D")
def run(lanes):
    b = damperx.batch(car, damperx.LMFC(), road, n_roads=12, seed=4, duration=1.0, lanes=lanes,
                      sensor_noise=damperx.SensorNoise(heave=1e-4), progress=False)
    m = b.metrics.select_dtypes("number").to_numpy(dtype=np.float64)
    return hashlib.sha256(np.ascontiguousarray(m).tobytes()).hexdigest()
print(json.dumps({"info": damperx.build_info(), "scalar": run(1),
                  "lanes": [run(n) for n in (2, 4, 8)]}))
"""


def _child(simd: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, DAMPERX_SIMD=simd)
    return subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                          env=env, timeout=300)


def test_build_info_names_the_active_path():
    info = damperx.build_info()
    assert info["simd"] in info["simd_supported"]
    assert "sse2" in info["simd_supported"]
    assert set(info["simd_supported"]) <= {"sse2", "avx2", "avx512"}
    # the width of the path's one vector type: SSE2 two doubles, AVX2 four, AVX-512 eight
    assert info["lanes"] == {"sse2": 1, "avx2": 4, "avx512": 8}[info["simd"]]
    assert info["version"] == damperx.__version__
    if os.environ.get("DAMPERX_SIMD") is None:
        # unforced, the widest path the CPU has runs
        assert info["simd"] == info["simd_supported"][-1]


def test_every_path_gives_the_scalar_bits():
    import json

    supported = damperx.build_info()["simd_supported"]
    seen = {}
    for simd in supported:
        p = _child(simd)
        assert p.returncode == 0, p.stderr
        out = json.loads(p.stdout.strip().splitlines()[-1])
        assert out["info"]["simd"] == simd
        assert out["info"]["simd_env"] == simd
        assert out["info"]["lanes"] == {"sse2": 1, "avx2": 4, "avx512": 8}[simd]
        assert out["lanes"] == [out["scalar"]] * 3, simd
        seen[simd] = out["scalar"]
    assert len(set(seen.values())) == 1, seen


@pytest.mark.parametrize("value", ["neon", "avx1024"])
def test_a_bad_path_is_a_parameter_error(value):
    p = subprocess.run(
        [sys.executable, "-c",
         "import damperx\n"
         "try:\n"
         "    damperx.build_info()\n"
         "except damperx.ParameterError as e:\n"
         "    print('PARAM', e.parameter, e)\n"],
        capture_output=True, text=True, env=dict(os.environ, DAMPERX_SIMD=value), timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("PARAM DAMPERX_SIMD"), p.stdout
    assert "sse2, avx2 or avx512" in p.stdout
