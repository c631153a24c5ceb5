"""The peers a user would pick instead of damperx, on the canonical ensemble, in one process.

Same work for every peer: the canonical case of ``bench_batch.py`` (paper car, LMFC Table 2,
ISO 8608 class C, 20 m/s, dt = 1 ms, 10 s measured + 1 s warm-up per road), the closed loop in
the matrix form ``dx = A x + B w`` of ``damperx.linear.state_space`` (17 states), RK4 in
float64, per-road sums of squares and peaks of heave, pitch and roll after the warm-up. The
peers' roads are pre-generated (``bench_batch.peer_inputs``: corner inputs at every half step)
and their generation is not timed; their compile time is excluded (each runs once on the same
shapes before it is timed). damperx's time includes generating its roads; it is timed on the
same work (``metrics=SAME_WORK``: only the body group is streamed) and with every metric.

- numpy: ``bench_batch.peer_rk4`` (all roads an ``(n_roads, 17)`` array, BLAS products).
- numba: ``@njit(parallel=True)``, ``prange`` over roads, the matrix-vector products as loops
  over the fixed 17 x 17 matrix (the form numba compiles best), one thread per core.
- JAX: ``jit`` of a ``lax.scan`` over the steps, the state ``(n_roads, 17)``, float64
  (``jax_enable_x64``), on the CPU.

Every peer is checked against the numpy peer on the same roads (heave/pitch/roll RMS and peaks
to 1e-9 relative), and the numpy peer against ``damperx.simulate`` in ``bench_batch.py``.

Usage (numba and jax are the ``bench`` extra: ``pip install -e '.[bench]'``)::

    python benches/bench_peers.py                 # 2000 damperx roads, 200 roads per peer
    python benches/bench_peers.py --quick         # 200 damperx roads, 40 per peer
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import warnings  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_batch as bb  # noqa: E402

import damperx  # noqa: E402

# The paper car's linear tyre pulls on class C at 20 m/s (README: findings); the benchmark
# times that documented case as it is.
warnings.simplefilter("ignore", damperx.ModelValidityWarning)


#: What every peer computes, as damperx's columns.
SAME_WORK = [f"{q}_{s}" for q in ("heave", "pitch", "roll") for s in ("rms", "peak")]


def numba_peer():
    """The numba RK4, compiled on first call."""
    import numba
    from numba import njit, prange

    @njit(inline="always")
    def deriv(a, bws, y, out):
        # out = A y + (B w)_s, summed in the order the numpy peer's products use
        n = a.shape[0]
        for i in range(n):
            acc = bws[i]
            for j in range(n):
                acc += a[i, j] * y[j]
            out[i] = acc

    @njit(inline="always")
    def advance(x, ch, k, out):
        for i in range(x.shape[0]):
            out[i] = x[i] + ch * k[i]

    @njit(parallel=True, fastmath=False, cache=False)
    def rk4(a, b8, w, n_steps, warm_steps, h):
        n_roads = w.shape[1]
        n = a.shape[0]
        ssq = np.zeros((n_roads, 3))
        peak = np.zeros((n_roads, 3))
        body = (0, 2, 4)
        for r in prange(n_roads):
            x = np.zeros(n)
            xs = np.zeros(n)
            k1 = np.zeros(n)
            k2 = np.zeros(n)
            k3 = np.zeros(n)
            k4 = np.zeros(n)
            bw = np.zeros((3, n))
            for k in range(n_steps):
                for s in range(3):
                    for i in range(n):
                        acc = 0.0
                        for j in range(8):
                            acc += b8[i, j] * w[2 * k + s, r, j]
                        bw[s, i] = acc
                deriv(a, bw[0], x, k1)
                advance(x, 0.5 * h, k1, xs)
                deriv(a, bw[1], xs, k2)
                advance(x, 0.5 * h, k2, xs)
                deriv(a, bw[1], xs, k3)
                advance(x, h, k3, xs)
                deriv(a, bw[2], xs, k4)
                for i in range(n):
                    x[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                if k + 1 > warm_steps:
                    for q in range(3):
                        y = x[body[q]]
                        ssq[r, q] += y * y
                        if abs(y) > peak[r, q]:
                            peak[r, q] = abs(y)
        count = n_steps - warm_steps
        return np.sqrt(ssq / count), peak

    return rk4, f"numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} threads"


def jax_peer():
    """The JAX RK4 (jit of lax.scan), compiled on first call for each shape."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    def rk4(a, b8, w, n_steps, warm_steps, h):
        at, bt = a.T, b8.T
        n_roads = w.shape[1]
        bw = w @ bt  # (2 n + 1, roads, 17): the inputs' B w at every half step
        w0, wm, w1 = bw[0:-1:2], bw[1::2], bw[2::2]
        mask = (jnp.arange(n_steps) + 1 > warm_steps).astype(jnp.float64)

        def step(carry, inp):
            x, ssq, peak = carry
            b0, bm, b1, on = inp
            k1 = x @ at + b0
            k2 = (x + 0.5 * h * k1) @ at + bm
            k3 = (x + 0.5 * h * k2) @ at + bm
            k4 = (x + h * k3) @ at + b1
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            y = x[:, jnp.array([0, 2, 4])]
            ssq = ssq + on * y * y
            peak = jnp.where(on > 0, jnp.maximum(peak, jnp.abs(y)), peak)
            return (x, ssq, peak), None

        z = jnp.zeros((n_roads, 3))
        x0 = jnp.zeros((n_roads, a.shape[0]))
        (x, ssq, peak), _ = jax.lax.scan(step, (x0, z, z), (w0, wm, w1, mask))
        return jnp.sqrt(ssq / (n_steps - warm_steps)), peak

    f = jax.jit(rk4, static_argnums=(3, 4, 5))

    def run(a, b8, w, n_steps, warm_steps, h):
        r, p = f(jnp.asarray(a), jnp.asarray(b8), jnp.asarray(w), n_steps, warm_steps, h)
        return np.asarray(r.block_until_ready()), np.asarray(p)

    return run, f"jax {jax.__version__} on {jax.devices()[0].platform}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--roads", type=int, default=2000, help="roads damperx runs")
    ap.add_argument("--peer-roads", type=int, default=200,
                    help="roads each peer runs (rates are per road-second)")
    ap.add_argument("--chunk", type=int, default=100, help="roads per pre-generated chunk")
    ap.add_argument("--quick", action="store_true", help="CI-size variant")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    if args.quick:
        args.roads, args.peer_roads, args.chunk, args.repeats = 200, 40, 40, 1
    print(f"damperx {damperx.__version__} ({damperx.build_info()['simd']}), numpy "
          f"{np.__version__}, Python {platform.python_version()}, {os.cpu_count()} cores, load "
          f"average {os.getloadavg()[0]:.2f}")
    car, ctrl = damperx.Vehicle(), damperx.LMFC()
    ss = damperx.linear.state_space(car, ctrl)
    a = np.ascontiguousarray(ss["A"], dtype=np.float64)
    b8 = np.ascontiguousarray(np.asarray(ss["B"])[:, :8], dtype=np.float64)
    n_steps = int(round((bb.WARMUP + bb.DURATION) / bb.DT))
    warm_steps = int(round(bb.WARMUP / bb.DT))
    rng = np.random.default_rng(bb.SEED)
    chunks = []
    done = 0
    while done < args.peer_roads:
        m = min(args.chunk, args.peer_roads - done)
        chunks.append(bb.peer_inputs(m, n_steps, car.wheelbase, rng)[0])
        done += m

    rates: dict[str, float] = {}
    results: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def time_peer(name, fn):
        fn(a, b8, chunks[0], n_steps, warm_steps, bb.DT)  # compile on the timed shapes
        best = np.inf
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            out = [fn(a, b8, w, n_steps, warm_steps, bb.DT) for w in chunks]
            best = min(best, time.perf_counter() - t0)
        results[name] = (np.vstack([o[0] for o in out]), np.vstack([o[1] for o in out]))
        rates[name] = args.peer_roads * bb.DURATION / best
        print(f"  {name:7s}: {best:8.3f} s for {args.peer_roads} roads  "
              f"{rates[name]:10,.0f} road-s/s")

    print(f"\npeers, {args.peer_roads} pre-generated roads in chunks of {args.chunk} (best of "
          f"{args.repeats}, compile excluded):")
    time_peer("numpy", lambda a, b, w, n, ws, h: bb.peer_rk4(a, b, w, n, ws)[:2])
    try:
        f, label = numba_peer()
        print(f"  ({label})")
        time_peer("numba", f)
    except ImportError as e:
        print(f"  numba not installed ({e}): pip install -e '.[bench]'")
    try:
        f, label = jax_peer()
        print(f"  ({label})")
        time_peer("jax", f)
    except ImportError as e:
        print(f"  jax not installed ({e}): pip install -e '.[bench]'")
    ref = results["numpy"]
    for name, (r, p) in results.items():
        err = max(np.max(np.abs(r - ref[0]) / ref[0]), np.max(np.abs(p - ref[1]) / ref[1]))
        assert err < 1e-9, (name, err)
        print(f"  {name} vs numpy: largest relative difference of RMS and peaks {err:.1e}")

    print(f"\ndamperx.batch, {args.roads} roads (road generation included):")
    # The peers' work: heave, pitch and roll RMS and peaks (metrics=SAME_WORK streams only
    # the body group); beside it, the full row of every metric.
    for label, metrics in (("same work", SAME_WORK), ("every metric", None)):
        for threads in (1, None):
            run = lambda: bb.canonical_batch(args.roads, threads, metrics=metrics)  # noqa: E731
            bb.canonical_batch(min(args.roads, 50), threads, metrics=metrics)
            b, best, _ = bb.best_of(run, args.repeats)
            key = f"damperx_{threads or 'all'}{'' if metrics else '_full'}"
            rates[key] = args.roads * bb.DURATION / best
            print(f"  {label:12s} {('1 thread' if threads else 'all threads'):11s}: "
                  f"{best:7.3f} s  {rates[key]:10,.0f} road-s/s")
            if metrics:
                same = b
            else:  # the selection's columns are the full row's, to the bit
                for m in SAME_WORK:
                    assert np.array_equal(same.metrics[m], b.metrics[m]), m
    print("\nratios (road-s/s):")
    for d in ("damperx_1", "damperx_all", "damperx_1_full", "damperx_all_full"):
        for p in ("numpy", "numba", "jax"):
            if p in rates:
                print(f"  {d} / {p}: {rates[d] / rates[p]:6.1f}x")
    peers = [p for p in ("numpy", "numba", "jax") if p in rates]
    best_peer = max(peers, key=lambda p: rates[p])
    print(f"  best peer: {best_peer}; damperx (all threads) / best peer: same work "
          f"{rates['damperx_all'] / rates[best_peer]:.1f}x (target 10x), every metric "
          f"{rates['damperx_all_full'] / rates[best_peer]:.1f}x (target 6x)")
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
