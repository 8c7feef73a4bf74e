"""The ``des-swarm`` command line.

Bad input (unknown key, wrong type, out-of-range value, malformed or
non-UTF-8 TOML, obstacle outside the area, no room for the agents, an
output folder that cannot take the run) prints one line naming the key, the
value and what is allowed, and exits with status 2, without a traceback;
every such check that needs no simulation is made before one starts.
Expected failures of the surroundings (I/O, permissions, an unreachable
scheduler) print one line and exit 1; Ctrl-C exits 130. Anything else is a
bug: one line says where the full traceback was written (``--debug`` shows
it instead), and the exit status is 1.
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
import tempfile
import traceback
import warnings
from pathlib import Path

from . import catalog
from .config import ConfigError, ExternalError, load, parse_overrides, reference
from .provenance import describe

EXIT_BAD_INPUT = 2
EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130
DEFAULT_OUT = "runs/latest"
"""The scratch directory of ``des-swarm run``: replaced by the next run without --force."""

SUMMARY_ROWS = (
    ("seed", "{}"),
    ("sim_time", "{:.2f} s"),
    ("wall_time", "{:.2f} s"),
    ("coverage", "{:.2%}"),
    ("accessible_coverage", "{:.2%}"),
    ("time_to_coverage_50", "{} s"),
    ("time_to_coverage_90", "{} s"),
    ("time_to_coverage_99", "{} s"),
    ("time_to_coverage_100", "{} s"),
    ("min_agent_distance", "{:.2f} m"),
    ("min_obstacle_distance", "{:.2f} m"),
    ("distance_travelled", "{:.1f} m"),
    ("messages_sent", "{}"),
    ("messages_delivered", "{}"),
    ("messages_dropped", "{}"),
    ("bytes_sent", "{}"),
    ("agent_steps", "{}"),
)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block), status 2, like every other bad input."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"des-swarm: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="des-swarm",
        description="Discrete-event simulation of sensor-based multi-agent exploration.",
    )
    ap.add_argument(
        "--version", action="version", version=describe(), help="package, model and git version"
    )
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate one scenario (default: the paper's)")
    run.add_argument(
        "scenario",
        nargs="?",
        help="scenario TOML file or shipped name (default: the paper's; "
        f"shipped: {', '.join(catalog.names('scenario'))})",
    )
    run.add_argument("--seed", type=int, default=None, help="seed (default: sim.seed, 0)")
    run.add_argument(
        "--out",
        default=DEFAULT_OUT,
        help=f"output directory (default: {DEFAULT_OUT}, replaced by every run)",
    )
    run.add_argument(
        "--force", action="store_true", help="replace an earlier run in the --out directory"
    )
    run.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key in dotted form, e.g. --set radio.loss=0.5 (repeatable)",
    )
    run.add_argument(
        "--snapshots",
        metavar="T1,T2,...",
        help="times (s) for snapshots.png, e.g. 9,23,60 (sets metrics.snapshots)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument("--no-figures", action="store_true", help="skip map.png")
    sw = sub.add_parser("sweep", help="run an experiment: factors x levels x replications")
    sw.add_argument(
        "experiment",
        help=f"experiment TOML file or shipped name ({', '.join(catalog.names('experiment'))})",
    )
    sw.add_argument("--out", required=True, help="output directory (reuse it to resume)")
    _study_options(sw)
    sw.add_argument(
        "--parquet", action="store_true", help="also write runs.parquet and timeseries.parquet"
    )
    sw.add_argument("--workers", type=int, default=None, help="parallel runs (default 2)")
    sw.add_argument("--scheduler", help="address of a Dask scheduler, e.g. tcp://host:8786")
    sw.add_argument(
        "--dask-local", action="store_true", help="start a dask.distributed LocalCluster"
    )
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    tn = sub.add_parser("tune", help="tune the recalculation criteria per radio profile")
    tn.add_argument(
        "tuning",
        help=f"tuning TOML file or shipped name ({', '.join(catalog.names('tuning'))})",
    )
    tn.add_argument("--out", required=True, help="output directory (reuse it to resume)")
    _study_options(tn)
    tn.add_argument("--workers", type=int, default=None, help="parallel runs (default 2)")
    tn.add_argument("--scheduler", help="address of a Dask scheduler")
    tn.add_argument("--dask-local", action="store_true", help="start a dask LocalCluster")
    tn.add_argument("--quiet", action="store_true", help="no progress lines")
    pl = sub.add_parser("plot", help="redraw every figure of a run from its output directory")
    pl.add_argument("dir", help="run output directory (des-swarm run --out DIR)")
    pl.add_argument("--out", metavar="FIGDIR", help="directory for the figures (default: DIR)")
    an = sub.add_parser("animate", help="render a replay of a run to a GIF (or MP4 with ffmpeg)")
    an.add_argument("dir", help="run output directory (des-swarm run --out DIR)")
    an.add_argument(
        "--out", metavar="FILE", help="video file, .gif or .mp4 (default: DIR/replay.gif)"
    )
    an.add_argument("--fps", type=int, default=15, help="frames per second (default 15)")
    an.add_argument(
        "--speed", type=float, default=6.0, help="simulated seconds per video second (default 6)"
    )
    an.add_argument(
        "--dpi", type=int, default=100, help="frame resolution (default 100: 640 x 720)"
    )
    an.add_argument("--quiet", action="store_true", help="no progress bar")
    rp = sub.add_parser("report", help="(re)write the report of a sweep directory")
    rp.add_argument("dir", help="sweep output directory")
    sub.add_parser("keys", help="print every config key with its default and meaning")
    st = sub.add_parser("study", help="run the communication study: pilot, power, runs, report")
    st.add_argument("study", nargs="?", default="experiments/study.toml", help="study TOML file")
    st.add_argument("--out", required=True, help="output directory (reuse it to resume)")
    st.add_argument("--quick", action="store_true", help="the small version (minutes)")
    st.add_argument("--workers", type=int, default=None, help="parallel runs (default 2)")
    st.add_argument("--scheduler", help="address of a Dask scheduler")
    st.add_argument("--dask-local", action="store_true", help="start a dask LocalCluster")
    st.add_argument("--quiet", action="store_true", help="no progress bars")
    for p in sub.choices.values():
        p.add_argument(
            "--debug", action="store_true", help="show the full traceback of an internal error"
        )
    return ap


def _study_options(p: argparse.ArgumentParser) -> None:
    """``--set``, ``--replications`` and ``--allow-mixed-versions`` of sweep and tune."""
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key for every run, e.g. --set sim.t_max=30 (repeatable); "
        "applied before validation and recorded in experiment.toml",
    )
    p.add_argument(
        "--replications",
        type=int,
        metavar="N",
        help="replications per level (tune: search seeds) instead of the file's",
    )
    p.add_argument(
        "--allow-mixed-versions",
        action="store_true",
        help="reuse finished runs made by another model version (runs.csv tells which)",
    )


def _replications(n: int | None) -> int | None:
    if n is not None and n < 1:
        raise ConfigError(f"--replications {n} is not allowed; allowed: an integer >= 1")
    return n


def _fmt(value, pattern: str) -> str:
    if value is None:
        return "never"
    return pattern.format(value)


def cmd_run(args: argparse.Namespace) -> int:
    """``des-swarm run``."""
    from . import write_run
    from .results.output import check_run_dir
    from .sim.simulation import Simulation

    overrides = parse_overrides(args.overrides)
    if args.snapshots:
        try:
            overrides["metrics.snapshots"] = [float(t) for t in args.snapshots.split(",")]
        except ValueError:
            raise ConfigError(
                f"--snapshots {args.snapshots!r} is malformed; allowed: times in seconds "
                "separated by commas, e.g. 9,23,60"
            ) from None
    scenario = catalog.resolve(args.scenario, "scenario") if args.scenario else None
    cfg = load(scenario, overrides)
    replace = args.force or args.out == DEFAULT_OUT
    _checked(check_run_dir, args.out, replace)  # before the simulation, not after it
    sim = Simulation(cfg, seed=args.seed, progress=not args.quiet)
    result = sim.run()
    out = _checked(write_run, result, Path(args.out), figures=not args.no_figures, replace=replace)
    width = max(len(k) for k, _ in SUMMARY_ROWS)
    for key, pattern in SUMMARY_ROWS:
        print(f"  {key:<{width}}  {_fmt(result.summary[key], pattern)}")
    print(f"  results in {out}/")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """``des-swarm sweep``."""
    from .study import experiment
    from .study.sweep import sweep

    workers = _workers(args)
    exp = experiment.load(
        args.experiment, parse_overrides(args.overrides), _replications(args.replications)
    )
    runs = sweep(
        exp,
        args.out,
        workers=workers,
        scheduler=args.scheduler,
        dask_local=args.dask_local,
        progress=not args.quiet,
        allow_mixed_versions=args.allow_mixed_versions,
        parquet=args.parquet,
    )
    counts = runs["status"].value_counts().to_dict()
    print(f"  {len(runs)} runs: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    print(f"  results in {args.out}/ (runs.csv, timeseries.csv, summary.md)")
    return 0 if counts.get("ok", 0) == len(runs) else 1


def _workers(args: argparse.Namespace) -> int:
    """--workers >= 1, and not next to --scheduler (whose cluster has its own); syntax checked."""
    from .study.sweep import check_scheduler

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers} is out of range; allowed: an integer >= 1")
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
        if args.workers is not None:
            raise ConfigError(
                f"--workers {args.workers} has no effect with --scheduler (the cluster's "
                "workers run the runs); allowed: one or the other"
            )
        if args.dask_local:
            raise ConfigError("--dask-local and --scheduler exclude each other; allowed: one")
    return 2 if args.workers is None else args.workers


def _checked(fn, *args, **kwargs):
    """Call ``fn``; a ValueError (a directory or option it refuses) is bad input."""
    try:
        return fn(*args, **kwargs)
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def cmd_tune(args: argparse.Namespace) -> int:
    """``des-swarm tune``."""
    from .study import tuning

    workers = _workers(args)
    spec = tuning.load(
        args.tuning, parse_overrides(args.overrides), _replications(args.replications)
    )
    tuning.tune(
        spec,
        args.out,
        workers=workers,
        scheduler=args.scheduler,
        dask_local=args.dask_local,
        progress=not args.quiet,
        allow_mixed_versions=args.allow_mixed_versions,
    )
    print(f"  results in {args.out}/ (summary.md, trials.csv, best.toml, holdout.csv)")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """``des-swarm report``."""
    from .study.report import write_report

    return _written(write_report, Path(args.dir))


def cmd_plot(args: argparse.Namespace) -> int:
    """``des-swarm plot``: every figure of a run, from its directory alone."""
    from .viz.plotting import plot_run

    return _written(plot_run, Path(args.dir), args.out)


def _written(write, *args) -> int:
    """Run a writer of files; a ValueError (bad directory) is bad input; list what it wrote."""
    try:
        paths = write(*args)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    for path in paths:
        print(f"  wrote {path}")
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    """``des-swarm animate``: a replay of a run, from its directory alone."""
    from .viz.animate import animate

    out = Path(args.out) if args.out else Path(args.dir) / "replay.gif"
    try:
        info = animate(
            args.dir, out, fps=args.fps, speed=args.speed, dpi=args.dpi, progress=not args.quiet
        )
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    print(
        f"  wrote {info.path}: {info.frames} frames, {info.frames / info.fps:.1f} s of video "
        f"for {info.t_end:g} s simulated ({info.speed:g} x), from {info.source}, "
        f"rendered in {info.render_seconds:.1f} s"
    )
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """``des-swarm study``."""
    from .study import study

    workers = _workers(args)
    spec = study.load(args.study, quick=args.quick)
    out = study.run(
        spec,
        args.out,
        workers=workers,
        scheduler=args.scheduler,
        dask_local=args.dask_local,
        progress=not args.quiet,
    )
    print(f"  study results in {out}/ (summary.md, levels.csv, comparisons.csv, power.csv)")
    return 0


def cmd_keys(args: argparse.Namespace) -> int:
    """``des-swarm keys``: the config reference as a Markdown table."""
    print("| key | default | meaning |")
    print("|---|---|---|")
    for key, default, doc in reference():
        print(f"| `{key}` | `{default}` | {doc} |")
    return 0


def _warning_line(message, category, filename, lineno, file=None, line=None):
    """Warnings as one ``des-swarm: warning:`` line on stderr, without source location."""
    print(f"des-swarm: warning: {message}", file=sys.stderr)


def _internal_error(exc: BaseException) -> int:
    """One line for a bug, the full traceback in a file; exit status 1."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    text = "".join(traceback.format_exception(exc))
    where = None
    try:
        fd, where = tempfile.mkstemp(prefix=f"des-swarm-{stamp}-", suffix=".log")
        with os.fdopen(fd, "w") as f:
            f.write(text)
    except OSError:
        where = None
    said = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    hint = f"full traceback in {where}" if where else "the traceback could not be saved"
    print(
        f"des-swarm: internal error: {said} ({hint}; rerun with --debug to see it here)",
        file=sys.stderr,
    )
    return EXIT_FAILURE


def _os_error(exc: OSError) -> str:
    what = exc.strerror or str(exc)
    name = exc.filename if exc.filename is not None else ""
    return f"{what}: {name}" if name else what


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help, or a malformed command line (one line, status 2)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    debug = getattr(args, "debug", False)
    commands = {
        "run": cmd_run,
        "sweep": cmd_sweep,
        "tune": cmd_tune,
        "report": cmd_report,
        "plot": cmd_plot,
        "animate": cmd_animate,
        "keys": cmd_keys,
        "study": cmd_study,
    }
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _warning_line  # restored on leaving the block
            return commands[args.command](args)
    except ConfigError as exc:
        print(f"des-swarm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("des-swarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `des-swarm keys | head`
        sys.stderr.close()
        return 0
    except ExternalError as exc:
        print(f"des-swarm: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except OSError as exc:  # I/O: disk full, permissions, a vanished directory
        if debug:
            raise
        print(f"des-swarm: error: {_os_error(exc)}", file=sys.stderr)
        return EXIT_FAILURE
    except Exception as exc:  # noqa: BLE001 - a bug: one line, the traceback in a file
        if debug:
            raise
        return _internal_error(exc)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
