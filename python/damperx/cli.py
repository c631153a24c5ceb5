"""The ``damperx`` command line: ``reproduce`` (the paper's comparison), ``sweep`` (a
parameter study into a resumable store) and ``optimize`` (controller gains).

Errors are one line on stderr, ``damperx COMMAND: error: ...``, exit status 2, whatever
raised them (``DAMPERX_TRACEBACK=1`` shows the traceback instead); warnings are one line each,
``damperx COMMAND: warning: ...`` (no source location: the command is where they arose).
Ctrl-C exits with 130; an interrupted sweep says how many chunks its store holds and how to
resume.

``--workers N`` runs chunks in N local processes started by ``forkserver`` where the platform
has it (else ``spawn``): each worker comes from a fresh interpreter (the fork server, which
imported damperx and ran nothing), so no thread, lock or buffer of the parent's is carried
into it (the engine is safe to fork as well: it keeps its thread pools per process), and
Ctrl-C reaches the parent alone (the workers finish their chunk and exit).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import shlex
import signal
import sys
import tomllib
import warnings
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from ._native import __version__
from .controllers import LMFC, PD
from .errors import DamperxError, param_error, require
from .reproduce import reproduce
from .study import (
    EXAMPLE_STUDY, TABLE2, Study, SweepInterrupted, config_help, evaluate, optimize, pareto,
    sweep,
)  # fmt: skip

#: Start method of the --workers processes, best first.
_START_METHODS = ("forkserver", "spawn")


def _quiet_worker() -> None:
    """A worker ignores Ctrl-C: the parent stops the sweep and the worker its chunk."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _worker_pool(n: int) -> ProcessPoolExecutor:
    """``n`` local worker processes (see the module docs)."""
    method = next(m for m in _START_METHODS if m in multiprocessing.get_all_start_methods())
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        # the server imports damperx once (an import runs no engine thread), so each worker
        # forked from it starts without importing it again
        ctx.set_forkserver_preload(["damperx.study.workers"])
    return ProcessPoolExecutor(n, mp_context=ctx, initializer=_quiet_worker)


def _reproduce(args: argparse.Namespace) -> int:
    rows = reproduce(args.out)
    print(f"wrote figures and comparison table to {args.out}/")
    for r in rows:
        print(
            f"  {r['road']:7s} {r['quantity']:28s} PD {r['PD']:10.4g}  LMFC {r['LMFC']:10.4g}"
            f"  LMFC/PD {r['LMFC/PD']:.3f}"
        )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    if args.example:
        print(EXAMPLE_STUDY, end="")
        return 0
    if args.config is None or args.store is None:
        raise param_error(
            "sweep",
            "give a study TOML and --store FOLDER "
            "(damperx sweep --example prints a study)",
            keyed=True,
        )  # fmt: skip
    study = Study.from_toml(args.config)
    executor = None
    client = None
    if args.scheduler:
        Client = require("dask.distributed", "dask", "damperx sweep --scheduler").Client
        client = Client(args.scheduler)
        executor = client.get_executor()
    elif args.workers is not None:
        executor = _worker_pool(args.workers)
    try:
        res = sweep(study, store=args.store, executor=executor, progress=not args.no_progress)
    finally:
        if client is not None:
            client.close()
        elif executor is not None:
            executor.shutdown(cancel_futures=True)
    print(
        f"{study.n_points} points x {study.n_roads} roads in {res.store}: computed "
        f"{res.computed} of {res.n_chunks} chunks ({res.n_chunks - res.computed} were stored), "
        f"{res.computed_runs} of {res.n_runs} runs"
    )
    if res.n_refused:
        first = min(study.refused)
        print(f"{res.n_refused} of {study.n_points} points refused by the engine (not run; "
              f"the summary's refused column says why), e.g. point {first}: "
              f"{study.refused[first]}")  # fmt: skip
    varying = [c for c in study.parameter_columns if res.summary[c].nunique(dropna=False) > 1]
    shown = ["seat_aw_mean", "force_peak_max", "travel_peak_max"]
    # a study of a few columns ([run] metrics) shows those it has
    cols = ["point", *varying, *(c for c in shown if c in res.summary.columns)]
    if res.n_refused:
        cols.append("refused")
    table = res.summary[cols].head(args.show)
    if res.n_refused:  # the reason in full is above and in the store; here a marker
        table = table.assign(refused=table["refused"].str.split(" ").str[0])
    print(table.to_string(index=False))
    return 0


def _optimize(args: argparse.Namespace) -> int:
    with open(args.config, "rb") as f:
        raw = tomllib.load(f)
    opt = dict(raw.pop("optimize", {}))
    raw.setdefault("run", {}).setdefault("n_roads", 16)
    study = Study(raw)
    if study.n_points != 1:
        raise param_error(
            "optimize",
            "the scenario of an optimisation must not have axes",
            keyed=True,
        )
    car, _, road = study.objects[0]
    p = study.points[0]
    known = {"controller", "objective", "objective_stat", "max_force", "max_travel",
             "constraint_stat", "params", "x0", "bounds", "method", "maxiter", "tol", "pareto"}
    for k in opt:
        if k not in known:
            raise param_error(
                f"optimize.{k}",
                f"unknown key (expected one of {sorted(known)})",
                keyed=True,
            )
    kw = dict(n_roads=study.n_roads, seed=study.seed, speed=p["speed"],
              duration=p["duration"], dt=p["dt"])  # fmt: skip
    kind = opt.pop("controller", "lmfc")
    front = opt.pop("pareto", None)
    res = optimize(car, road, kind, **kw, **opt)
    stat = opt.get("constraint_stat", "max")
    ev = {k: v for k, v in opt.items() if k in ("objective", "objective_stat")}
    paper = evaluate(car, _paper(kind), road, constraint_stat=stat, **kw, **ev)
    print(f"{kind} optimum over {study.n_roads} roads (seed {study.seed}), "
          f"{res.n_evaluations} evaluations:")  # fmt: skip
    print("  gains  " + ", ".join(f"{k} {v:.4g}" for k, v in res.gains.items()))
    if kind == "lmfc":
        print("  equals PD " + ", ".join(f"{k} {v:.4g}" for k, v in res.effective_pd.items())
              + " at r = 0")  # fmt: skip
    print(f"  objective {res.objective:.4g}, peak force ({stat}) {res.force:.4g} N, "
          f"peak travel ({stat}) {res.travel:.4g} m")  # fmt: skip
    print(f"paper Table 2 ({', '.join(f'{k} {v:g}' for k, v in TABLE2.items())}) on the same "
          f"roads: objective {paper['objective']:.4g}, peak force {paper['force']:.4g} N, "
          f"peak travel {paper['travel']:.4g} m")  # fmt: skip
    if front:
        opt.pop("max_force", None)
        df = pareto(front, car, road, kind, **kw, **opt)
        print("Pareto front (comfort vs peak-force limit):")
        print(df.to_string(index=False))
    return 0


def _paper(kind: str) -> object:
    return LMFC() if kind == "lmfc" else PD()




def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="damperx",
        description="damperx: active-suspension simulation. Errors print one line "
        "(exit status 2); DAMPERX_TRACEBACK=1 shows the traceback.",
    )
    parser.add_argument("--version", action="version", version=f"damperx {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    rep = sub.add_parser("reproduce", help="the paper's PD vs LMFC figures and table")
    rep.add_argument("--out", default="reproduce_out", help="output folder (default %(default)s)")
    rep.set_defaults(func=_reproduce)
    sw = sub.add_parser(
        "sweep", help="a parameter study into a resumable Parquet store",
        description="Run a parameter study (every point of the product of its axes over "
                    "n_roads roads) into a store folder; re-run to resume, or re-run a grown "
                    "study (more axis values, points or roads) to compute only what is new.",
        epilog=config_help(), formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    sw.add_argument("config", nargs="?", help="study TOML (sections below)")
    sw.add_argument("--store", help="result folder (re-run to resume)")
    sw.add_argument("--example", action="store_true", help="print a commented example study")
    sw.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 "
                                        "(needs pip install 'damperx[dask]')")  # fmt: skip
    sw.add_argument("--workers", type=_positive, metavar="N",
                    help="N local worker processes (forkserver or spawn started; default "
                         "in-process)")  # fmt: skip
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.add_argument("--show", type=int, default=20, help="summary rows to print")
    sw.set_defaults(func=_sweep)
    op = sub.add_parser("optimize", help="PD/LMFC gains minimising a comfort objective")
    op.add_argument("config", help="scenario TOML plus an [optimize] section")
    op.set_defaults(func=_optimize)
    return parser


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected an integer >= 1")
    return n


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    # damperx's own errors read as sentences; anything else says what it is
    return text if isinstance(e, (DamperxError, OSError)) else f"{type(e).__name__}: {text}"


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.command is None:
        parser.print_help()
        return 0
    argv = sys.argv[1:] if argv is None else argv
    shown = warnings.showwarning

    def show(message: Any, category: Any, filename: str, lineno: int, file: Any = None,
             line: Any = None) -> None:  # fmt: skip
        # the command is where a warning arose: no file and line of damperx's source
        text = " ".join(str(message).split())
        print(f"damperx {args.command}: warning: {category.__name__}: {text}",
              file=sys.stderr if file is None else file)  # fmt: skip

    warnings.showwarning = show
    try:
        return int(args.func(args))
    except SweepInterrupted as e:
        again = f" (damperx {shlex.join(argv)})" if e.store is not None else ""
        print(f"damperx {args.command}: {e}{again}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"damperx {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # noqa: BLE001 - the command line reports every error in one line
        if os.environ.get("DAMPERX_TRACEBACK") == "1":
            raise
        print(f"damperx {args.command}: error: {_one_line(e)}", file=sys.stderr)
        return 2
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    raise SystemExit(main())
