"""Batch.summary(), damperx.compare() and damperx.plot.

Independent references: numpy/scipy statistics computed here directly on ``batch.metrics``
(mean, ddof-1 std, percentiles, scipy.stats.t intervals); separate ``damperx.batch`` runs with
the same seed for the paired comparison; ``scipy.signal.welch`` for the PSD estimate; the
PNG file signature for saved figures.
"""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy import signal, stats  # noqa: E402

import damperx  # noqa: E402
from damperx import plot  # noqa: E402

CAR = damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0)
ROAD = damperx.ISO8608Road("C")
PD = damperx.PD(20.0, 5.0)
LMFC = damperx.LMFC(20.0, 5.0, -80.0, 80.0, -17.1)
KW = dict(duration=3.0, progress=False)
PNG = b"\x89PNG\r\n\x1a\n"


def check_param(exc_info, name: str) -> None:
    err = exc_info.value
    assert isinstance(err, damperx.ParameterError) and isinstance(err, ValueError)
    assert err.parameter == name, (err.parameter, str(err))


@pytest.fixture(scope="module")
def pd_batch():
    # the damped car's linear tyre pulls on ~0.2 % of one road's samples: the model's validity
    # is not what these tests read
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", damperx.ModelValidityWarning)
        return damperx.batch(CAR, PD, ROAD, n_roads=12, seed=5, record=["seat_accel"], **KW)


@pytest.fixture(scope="module")
def comparison():
    return damperx.compare({"PD": PD, "LMFC": LMFC}, CAR, ROAD, n_roads=10, seed=9, **KW)


# ---------------------------------------------------------------------------------------------
# summary()


def _reference_row(v: np.ndarray) -> dict[str, float]:
    n = v.size
    mean = np.mean(v)
    sem = np.std(v, ddof=1) / np.sqrt(n)
    lo, hi = stats.t.interval(0.95, n - 1, loc=mean, scale=sem)
    return dict(
        mean=mean, std=np.std(v, ddof=1), p5=np.percentile(v, 5), p50=np.median(v),
        p95=np.percentile(v, 95), ci95_low=lo, ci95_high=hi, n=n,
    )


def test_summary_against_numpy_scipy(pd_batch):
    s = pd_batch.summary()
    assert list(s.columns) == ["mean", "std", "p5", "p50", "p95", "ci95_low", "ci95_high", "n"]
    for col in ["seat_aw", "vibration_total", "msdv", "tyre_load_ratio_fl", "power_mean"]:
        want = _reference_row(pd_batch.metrics[col].to_numpy())
        for k, v in want.items():
            assert s.loc[col, k] == pytest.approx(v, rel=1e-12, abs=1e-300), (col, k)
    # Every numeric metric is there, the labels and flags are not.
    assert "comfort" not in s.index and "diverged" not in s.index and "divergence" not in s.index
    assert "comfort_level" not in s.index
    assert {"heave_rms", "seat_vdv", "force_peak", "travel_rms_rr"} <= set(s.index)
    assert (s["n"] == 12).all()


def test_summary_excludes_diverged_rows(pd_batch):
    # Mark two rows diverged (as the engine would for roads that blew up) and poison them: the
    # statistics must equal those of the remaining rows.
    b = pd_batch
    saved = b.metrics
    try:
        df = saved.copy()
        df.loc[[2, 7], "diverged"] = True
        df.loc[[2, 7], "seat_aw"] = [np.nan, 1e6]
        b.metrics = df
        s = b.summary()
    finally:
        b.metrics = saved
    keep = saved.drop(index=[2, 7])["seat_aw"].to_numpy()
    want = _reference_row(keep)
    for k, v in want.items():
        assert s.loc["seat_aw", k] == pytest.approx(v, rel=1e-12)
    assert s.loc["seat_aw", "n"] == 10


# ---------------------------------------------------------------------------------------------
# compare()


def test_compare_pairs_equal_separate_batches(comparison):
    # Reference: the two batches run separately with the same seed.
    a = damperx.batch(CAR, PD, ROAD, n_roads=10, seed=9, **KW).metrics
    b = damperx.batch(CAR, LMFC, ROAD, n_roads=10, seed=9, **KW).metrics
    for m in ["vibration_total", "seat_vdv", "tyre_load_ratio_rl"]:
        p = comparison.paired(m, "PD", "LMFC")
        np.testing.assert_array_equal(p["base"].to_numpy(), a[m].to_numpy())
        np.testing.assert_array_equal(p["other"].to_numpy(), b[m].to_numpy())
        np.testing.assert_array_equal(p["difference"].to_numpy(), (b[m] - a[m]).to_numpy())
        np.testing.assert_array_equal(p["ratio"].to_numpy(), (b[m] / a[m]).to_numpy())
    # Same roads: the road inputs are identical, the response differs.
    pd_v = comparison.metrics["PD"]["vibration_total"]
    assert (pd_v != comparison.metrics["LMFC"]["vibration_total"]).all()


def test_compare_table_against_scipy(comparison):
    t = comparison.table(["vibration_total", "seat_aw"])
    assert list(t.columns) == ["mean", "difference", "ci95_low", "ci95_high", "ratio", "n"]
    for m in ["vibration_total", "seat_aw"]:
        a = comparison.metrics["PD"][m].to_numpy()
        b = comparison.metrics["LMFC"][m].to_numpy()
        d = b - a
        lo, hi = stats.t.interval(0.95, d.size - 1, loc=d.mean(), scale=stats.sem(d))
        row = t.loc[(m, "LMFC")]
        assert row["mean"] == pytest.approx(b.mean(), rel=1e-12)
        assert row["difference"] == pytest.approx(d.mean(), rel=1e-12)
        assert row["ci95_low"] == pytest.approx(lo, rel=1e-12)
        assert row["ci95_high"] == pytest.approx(hi, rel=1e-12)
        assert row["ratio"] == pytest.approx(np.mean(b / a), rel=1e-12)
        assert row["n"] == 10
        base = t.loc[(m, "PD")]
        assert base["mean"] == pytest.approx(a.mean(), rel=1e-12)
        assert base["difference"] == 0.0 and base["ratio"] == 1.0
    # Default metric list works and reversing the base flips the sign of the difference.
    from damperx.compare import DEFAULT_METRICS

    assert len(comparison.table()) == 2 * len(DEFAULT_METRICS)
    rev = comparison.table(["seat_aw"], base="LMFC")
    assert rev.loc[("seat_aw", "PD"), "difference"] == pytest.approx(
        -t.loc[("seat_aw", "LMFC"), "difference"], rel=1e-12
    )


def test_compare_bad_input(comparison):
    for call, name in [
        (lambda: comparison.paired("nope"), "metric"),
        (lambda: comparison.paired("comfort"), "metric"),
        (lambda: comparison.paired("seat_aw", base="X"), "base"),
        (lambda: comparison.paired("seat_aw", other="X"), "other"),
        (lambda: comparison.table(["seat_aw", "nope"]), "metrics"),
        (lambda: comparison.table(base="nobody"), "base"),
        (lambda: damperx.compare({}, CAR, ROAD, n_roads=2), "entries"),
        (lambda: damperx.compare([PD], CAR, ROAD, n_roads=2), "entries"),
        (lambda: damperx.compare({"PD": PD}, CAR, ROAD, n_roads=0), "n_roads"),
        (lambda: damperx.compare({"PD": "pd"}, CAR, ROAD, n_roads=2), "controller"),
        (lambda: damperx.compare({"PD": PD}, CAR, ROAD, n_roads=2, controller=PD), "controller"),
    ]:
        with pytest.raises(damperx.ParameterError) as exc:
            call()
        check_param(exc, name)


def test_compare_entries_of_cars_controllers_and_hardware():
    # Reference: each entry run alone by damperx.batch with its own car, controller and
    # hardware and the same seed: compare() must drive every entry on the same roads and
    # change no bit of any of them.
    heavy = damperx.Vehicle(ms=1800.0, csf=1500.0, csr=1500.0, ct=100.0)
    slow = damperx.Actuator(bandwidth=8.0)
    noise = damperx.SensorNoise(heave_rate=0.01)
    entries = {
        "passive": (CAR, damperx.Passive()),
        "LMFC": LMFC,
        "LMFC, slow actuator": {"controller": LMFC, "actuator": slow},
        "LMFC, heavy, noisy": {"car": heavy, "controller": LMFC, "sensor_noise": noise},
    }
    cmp = damperx.compare(entries, CAR, ROAD, n_roads=4, seed=2, **KW)
    runs = {"passive": (CAR, damperx.Passive(), None, None), "LMFC": (CAR, LMFC, None, None),
            "LMFC, slow actuator": (CAR, LMFC, slow, None),
            "LMFC, heavy, noisy": (heavy, LMFC, None, noise)}  # fmt: skip
    # compare() gives every entry the longest of their default warm-ups (the passive paper
    # car starts at rest: 1 s), so that all read the same window
    for name, (car, ctrl, act, sn) in runs.items():
        ref = damperx.batch(car, ctrl, ROAD, n_roads=4, seed=2, actuator=act, sensor_noise=sn,
                            warmup=1.0, **KW).metrics  # fmt: skip
        cols = ["seat_aw", "force_rms_fl", "tyre_load_ratio_rl", "travel_peak_rr"]
        np.testing.assert_array_equal(cmp.metrics[name][cols].to_numpy(), ref[cols].to_numpy())
        assert cmp.entries[name] == {"car": car, "controller": ctrl, "actuator": act,
                                     "sensor_noise": sn}  # fmt: skip
    t = cmp.table(["seat_aw"])
    assert t.index.names == ["metric", "entry"]
    assert list(t.index.get_level_values("entry")) == list(entries)
    # the default hardware of compare() applies to entries that do not set their own
    sat = damperx.Actuator(saturation=300.0)
    both = damperx.compare({"a": LMFC, "b": {"controller": LMFC, "actuator": slow}}, CAR, ROAD,
                           n_roads=2, seed=2, actuator=sat, **KW)  # fmt: skip
    assert both.entries["a"]["actuator"] == sat and both.entries["b"]["actuator"] == slow


def test_compare_entry_errors_and_names():
    other_track = damperx.Vehicle(track=1.7, csf=1500.0, csr=1500.0, ct=100.0)
    for call, name in [
        (lambda: damperx.compare({"a": (CAR,)}, CAR, ROAD, n_roads=2), "entries"),
        (lambda: damperx.compare({"a": {"car": CAR}}, CAR, ROAD, n_roads=2), "entries"),
        (lambda: damperx.compare({"a": {"controller": PD, "gain": 1}}, CAR, ROAD, n_roads=2),
         "entries"),
        (lambda: damperx.compare({"a": PD}, road=ROAD, n_roads=2), "car"),
        # two tracks on one isotropic random road are two different road pairs
        (lambda: damperx.compare({"a": PD, "b": (other_track, PD)}, CAR, ROAD, n_roads=2),
         "road"),
        (lambda: damperx.compare({"a": PD, "b": LMFC}, CAR, ROAD, n_roads=2, dt=-1.0), "dt"),
    ]:
        with pytest.raises(damperx.ParameterError) as exc:
            call()
        check_param(exc, name)
    with pytest.raises(damperx.ParameterError, match="entry 'b'"):
        damperx.compare({"a": PD, "b": "pd"}, CAR, ROAD, n_roads=2)
    # with the track width given, every entry drives the same surface
    road = damperx.ISO8608Road("C", track_width=1.6)
    cmp = damperx.compare({"a": PD, "b": (other_track, PD)}, CAR, road, n_roads=2, **KW)
    assert cmp.names == ["a", "b"]


def test_compare_warning_names_the_entry():
    # compares with: the warning damperx.batch gives for the same entry, which compare() must
    # say again with the entry's name (the paper's undamped car pulls its tyres, the damped
    # one does not)
    paper = damperx.Vehicle()
    with pytest.warns(damperx.ModelValidityWarning) as alone:
        damperx.batch(paper, LMFC, ROAD, n_roads=2, seed=1, **KW)
    with pytest.warns(damperx.ModelValidityWarning) as rec:
        damperx.compare({"damped": LMFC, "paper car": (paper, LMFC)}, CAR, ROAD, n_roads=2,
                        seed=1, **KW)  # fmt: skip
    msgs = [str(w.message) for w in rec if w.category is damperx.ModelValidityWarning]
    assert msgs == [f"entry 'paper car': {alone[0].message}"], msgs


def test_default_metrics_are_reachable_from_damperx_compare():
    # damperx.compare is the function (the module hides behind it): the names its docs cite
    import importlib

    module = importlib.import_module("damperx.compare")
    assert damperx.compare.DEFAULT_METRICS == module.DEFAULT_METRICS
    assert all(m in damperx.METRIC_UNITS for m in damperx.compare.DEFAULT_METRICS)


# ---------------------------------------------------------------------------------------------
# plots


def test_welch_matches_scipy():
    # Reference: scipy.signal.welch with its defaults (Hann, 50 % overlap, constant detrend).
    rng = np.random.default_rng(3)
    x = rng.standard_normal(5000) + 0.3
    for nper in (256, 1000, 777):
        f, p = plot.welch(x, 500.0, nper)
        fs_, ps = signal.welch(x, 500.0, nperseg=nper)
        np.testing.assert_allclose(f, fs_, rtol=1e-14)
        np.testing.assert_allclose(p, ps, rtol=1e-10)


def _png(path) -> bool:
    return path.read_bytes()[:8] == PNG


def test_seat_psd_from_runs_and_batches(tmp_path, pd_batch, comparison):
    from matplotlib.figure import Figure

    runs = {name: b.replay(0) for name, b in comparison.batches.items()}
    fig = plot.seat_psd(runs, path=tmp_path / "psd_runs.png")
    assert isinstance(fig, Figure) and _png(tmp_path / "psd_runs.png")
    ax = fig.axes[0]
    assert [ln.get_label().split(" (")[0] for ln in ax.get_lines()] == ["PD", "LMFC"]
    # The r.m.s. in the label against numpy on the replayed seat trace after the warm-up
    # (3 significant digits printed).
    run = runs["PD"]
    k0 = int(round(run.meta["warmup"] / run.meta["dt"]))
    seat = run.body_accel[:, 0] - 0.2 * run.body_accel[:, 1] + 0.37 * run.body_accel[:, 2]
    rms = float(ax.get_lines()[0].get_label().split("r.m.s. ")[1].split(" ")[0])
    assert rms == pytest.approx(np.sqrt(np.mean(seat[k0:] ** 2)), rel=5e-3)
    fig = plot.seat_psd({"PD (batch)": pd_batch}, weighted=True, path=tmp_path / "psd_batch.png")
    assert _png(tmp_path / "psd_batch.png")
    with pytest.raises(damperx.ParameterError) as exc:
        plot.seat_psd(comparison)  # batches without the seat trace
    check_param(exc, "runs_or_batches")
    with pytest.raises(damperx.ParameterError) as exc:
        plot.seat_psd(runs, resolution=0.0)
    check_param(exc, "resolution")


def test_comfort_distribution_and_traces(tmp_path, pd_batch, comparison):
    fig = plot.comfort_distribution(comparison, path=tmp_path / "dist.png")
    assert _png(tmp_path / "dist.png")
    # Band edges inside the data range are drawn as vertical lines on both panels.
    lo = min(df["vibration_total"].min() for df in comparison.metrics.values())
    hi = max(df["vibration_total"].max() for df in comparison.metrics.values())
    xs = {round(float(ln.get_xdata()[0]), 6) for ln in fig.axes[0].get_lines()}
    inside = {e for e in damperx.comfort.BAND_EDGES if lo < e < hi}
    assert inside <= xs
    fig = plot.comfort_distribution(pd_batch, metric="seat_vdv", bins=10)
    assert fig.axes[0].get_lines() == []  # no comfort bands for a VDV
    with pytest.raises(damperx.ParameterError) as exc:
        plot.comfort_distribution(pd_batch, metric="nope")
    check_param(exc, "metric")
    run = pd_batch.replay(1)
    qs = ["seat_accel", "seat_accel_wk", "pitch", "forces"]
    fig = plot.traces(run, quantities=qs, path=tmp_path / "tr.png")
    assert _png(tmp_path / "tr.png") and len(fig.axes) == 4
    y = fig.axes[0].get_lines()[0].get_ydata()
    acc = run.body_accel
    np.testing.assert_allclose(y, acc[:, 0] - 0.2 * acc[:, 1] + 0.37 * acc[:, 2])
    with pytest.raises(damperx.ParameterError) as exc:
        plot.traces(run, quantities=["bogus"])
    check_param(exc, "quantities")
    with pytest.raises(damperx.ParameterError) as exc:
        plot.traces(pd_batch)
    check_param(exc, "run")
