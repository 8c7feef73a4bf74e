"""Run an experiment's runs on a local process pool or a Dask cluster, resumably.

Every run is ``execute(run_id, config, seed)``, a pure function that
pickles cleanly, so it runs the same in a ``ProcessPoolExecutor`` or on a
``dask.distributed`` worker: same seed, same numbers, wherever it ran.

The output directory::

    DIR/experiment.toml          the resolved experiment (with --set, --replications
                                 and the driver's [provenance])
    DIR/runs/<run_id>.json       one finished run: factors, seed, status, summary, provenance
    DIR/runs/<run_id>.ts.csv     its time series
    DIR/runs.csv                 one row per run (assembled at the end), with the
                                 provenance of the code that made it
    DIR/timeseries.csv           every run's time series, with its run_id, level,
                                 replication, seed and factor columns (no merge needed)
    DIR/runs.parquet, timeseries.parquet   the same tables, with parquet=True (--parquet)
    DIR/summary.csv, summary.md, paired.csv, plots/   the report (des_swarm.study.report)

Resumable and loss-free: the driver writes each finished run atomically
(time series first, then the JSON, whose presence marks the run done), so
after a crash or Ctrl-C the same command redoes only the runs without a
JSON; a run's id is a hash of its resolved config, seed and the model
version (:data:`des_swarm.provenance.MODEL_VERSION`), so it is done exactly
once, and a resume after a change of the model reruns every run rather than
mixing results of two models (``allow_mixed_versions=True``,
``--allow-mixed-versions``, reuses the older runs; runs.csv shows each run's
version). A run that raises is recorded with its error (status
``error``), does not stop the sweep, and is retried by the next invocation.
A result file that cannot be read (truncated, not JSON) is moved aside to
``runs/<run_id>.corrupt-<k>.json``, reported with a :class:`CorruptRunWarning`,
and its run is redone.

A sweep directory belongs to one experiment: sweeping a different one into it
(other factors, levels, fixed settings, scenario, seed, design or metrics;
the number of replications and the name may change) is refused, naming the difference, and
a non-empty folder that is not a sweep is refused too. Local pool workers die
with the driver, even when it is killed with SIGKILL (``PR_SET_PDEATHSIG`` on
Linux, and a watchdog thread that polls the parent elsewhere).
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

import pandas as pd
import tomli_w
from tqdm import tqdm

from ..config import ConfigError, ExternalError, from_dict
from ..provenance import MODEL_VERSION, provenance
from ..results.output import atomic_write
from ..results.records import nullable
from . import experiment as expmod

SWEEP_DEFAULTS = {"metrics.log_messages": False}
"""Overrides every sweep run gets unless the experiment sets them: no per-message log."""


def execute(run_id: str, config: dict[str, Any], seed: int) -> dict[str, Any]:
    """Run one simulation; never raises (an exception becomes a record with status ``error``)."""
    from ..sim.simulation import run

    t0 = time.perf_counter()
    try:
        result = run(from_dict(config), seed=seed)
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        return {
            "run_id": run_id,
            "status": "error",
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(),
            "wall": time.perf_counter() - t0,
            "provenance": provenance(),
        }
    return {
        "run_id": run_id,
        "status": "ok",
        "error": "",
        "summary": result.summary,
        "timeseries": result.timeseries,
        "wall": time.perf_counter() - t0,
        "provenance": provenance(),  # of the worker that ran it
    }


class CorruptRunWarning(UserWarning):
    """A stored run could not be read; it was moved aside and will be redone."""


class Store:
    """The runs already finished in an output directory."""

    def __init__(self, out: Path):
        self.out = out
        self.dir = out / "runs"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.alias: dict[str, str] = {}  # run_id -> the stored run_id of an older model's run

    def _id(self, run_id: str) -> str:
        return self.alias.get(run_id, run_id)

    def done(self, run_id: str) -> bool:
        """Whether ``run_id`` finished without error (a corrupt record is moved aside: no)."""
        rec = self.record(run_id)
        return rec is not None and rec.get("status") == "ok"

    def timeseries_path(self, run_id: str) -> Path:
        """Where a run's time series is stored."""
        return self.dir / f"{self._id(run_id)}.ts.csv"

    def other_versions(self, specs: list[expmod.RunSpec], reuse: bool) -> dict[str, int]:
        """Finished runs of ``specs``' configs stored under another model version.

        Returns ``{model version: count}``; with ``reuse``, they stand in for
        the planned runs (:attr:`alias`), else they are left alone (rerun).
        """
        wanted = {expmod.config_hash(s.config): s for s in specs if not self.done(s.run_id)}
        found: dict[str, int] = {}
        if not wanted:
            return found
        for path in sorted(self.dir.glob("*.json")):
            rec = None if ".corrupt-" in path.name else self._load(path)
            if rec is None:
                continue
            spec = wanted.get(rec.get("config_hash", rec.get("run_id")))
            if spec is None or rec.get("status") != "ok" or rec["run_id"] == spec.run_id:
                continue
            version = str((rec.get("provenance") or {}).get("model_version", "unknown"))
            found[version] = found.get(version, 0) + 1
            if reuse:
                self.alias[spec.run_id] = rec["run_id"]
        return found

    def write(self, spec: expmod.RunSpec, record: dict[str, Any], t_max: float) -> None:
        """Persist one finished run atomically (time series first, then the record)."""
        ts = record.pop("timeseries", None)
        if ts is not None:
            frame = pd.DataFrame.from_records(ts)
            atomic_write(self.dir / f"{spec.run_id}.ts.csv", lambda f: frame.to_csv(f, index=False))
        row = {
            "run_id": spec.run_id,
            "config_hash": expmod.config_hash(spec.config),
            "level": spec.level,
            "replication": spec.replication,
            "seed": spec.seed,
            "factors": spec.factors,
            "t_max": t_max,
            **record,
        }
        text = json.dumps(row, indent=1, default=_json_default)
        atomic_write(self.dir / f"{spec.run_id}.json", lambda f: f.write(text))

    def record(self, run_id: str) -> dict[str, Any] | None:
        """The stored record of a run, if any; a corrupt one is moved aside and counts as none."""
        return self._load(self.dir / f"{self._id(run_id)}.json")

    def _load(self, path: Path) -> dict[str, Any] | None:
        """A record file's contents; a corrupt one is moved aside (reported) and gives None."""
        if not path.is_file():
            return None
        try:
            rec = json.loads(path.read_text(encoding="utf-8"))
            ok = isinstance(rec, dict) and isinstance(rec.get("status"), str)
            if ok and rec["status"] == "ok":
                ok = isinstance(rec.get("summary"), dict)
        except (UnicodeDecodeError, json.JSONDecodeError):
            ok = False
        if ok:
            return rec
        self._move_aside(path)
        return None

    def _move_aside(self, path: Path) -> None:
        run_id = path.name.removesuffix(".json")
        k = 0
        while (self.dir / f"{run_id}.corrupt-{k}.json").exists():
            k += 1
        aside = self.dir / f"{run_id}.corrupt-{k}.json"
        os.replace(path, aside)
        ts = self.dir / f"{run_id}.ts.csv"
        if ts.exists():
            os.replace(ts, self.dir / f"{run_id}.corrupt-{k}.ts.csv")
        warnings.warn(
            f"{path} could not be read; moved aside to {aside.name}, the run will be redone",
            CorruptRunWarning,
            stacklevel=3,
        )


def _json_default(x: Any) -> Any:
    if hasattr(x, "item"):
        return x.item()
    raise TypeError(f"not JSON serialisable: {x!r}")


def prepare(exp: expmod.Experiment) -> expmod.Experiment:
    """Add the sweep defaults (no message log) unless the experiment sets them."""
    fixed = {**SWEEP_DEFAULTS, **exp.fixed}
    return expmod.Experiment(
        exp.name,
        exp.scenario,
        exp.replications,
        exp.seed,
        exp.design,
        exp.factors,
        exp.base,
        fixed,
        exp.metrics,
    )


def sweep(
    exp: expmod.Experiment | str | Path,
    out: str | Path,
    workers: int = 2,
    scheduler: str | None = None,
    dask_local: bool = False,
    progress: bool = True,
    report: bool = True,
    overrides: dict[str, Any] | None = None,
    replications: int | None = None,
    allow_mixed_versions: bool = False,
    parquet: bool = False,
) -> pd.DataFrame:
    """Run every unfinished run of ``exp`` into ``out``; returns the runs table.

    Args:
        exp: The experiment, an experiment file, or a shipped experiment's name
            (``"comm_degradation"``).
        out: Output directory (created; reused to resume).
        workers: Local processes (ignored with Dask).
        scheduler: Address of a running Dask scheduler, e.g. ``tcp://10.0.0.5:8786``.
        dask_local: Start a ``dask.distributed.LocalCluster`` with ``workers`` workers.
        progress: Show a progress bar (runs done, failed, time left).
        report: Write the report (des_swarm.study.report) at the end.
        overrides: Dotted keys for every run (``--set``), applied before
            validation and recorded in ``experiment.toml``'s ``[set]``.
        replications: Replaces the experiment's replications (``--replications``).
        allow_mixed_versions: Reuse finished runs of the same configs made by
            another model version (runs.csv's ``model_version`` tells them apart).
        parquet: Also write ``runs.parquet`` and ``timeseries.parquet``.

    Returns:
        One row per planned run (nullable dtypes: a time never reached is <NA>).
    """
    if isinstance(exp, expmod.Experiment):
        if overrides or replications is not None:
            exp = _with(exp, overrides, replications)
    else:
        exp = expmod.load(exp, overrides, replications)
    exp = prepare(exp)
    out = Path(out)
    claim(out, exp.to_dict(), "experiment.toml", "sweep")
    if scheduler is not None:
        check_scheduler(scheduler)
    store = Store(out)
    text = tomli_w.dumps(exp.to_dict() | {"provenance": _plain(provenance())})
    atomic_write(out / "experiment.toml", lambda f: f.write(text))
    specs = exp.runs()
    others = store.other_versions(specs, reuse=allow_mixed_versions)
    if others:
        shown = ", ".join(f"{n} of model version {v}" for v, n in sorted(others.items()))
        if allow_mixed_versions:
            msg = f"{out}: reusing {shown} (now {MODEL_VERSION}): runs.csv mixes model versions"
        else:
            msg = (
                f"{out}: {shown} stored for these configs are not reused (model version now "
                f"{MODEL_VERSION}); they are rerun. allow_mixed_versions=True "
                "(--allow-mixed-versions) reuses them"
            )
        warnings.warn(msg, stacklevel=2)
    todo = [s for s in specs if not store.done(s.run_id)]
    bar = tqdm(
        total=len(specs),
        initial=len(specs) - len(todo),
        disable=not progress,
        unit="run",
        desc=exp.name,
        dynamic_ncols=True,
    )
    failed = 0
    try:
        for spec, record in execute_all(todo, workers, scheduler, dask_local):
            store.write(spec, record, spec.config.sim.t_max)
            failed += record["status"] != "ok"
            bar.update(1)
            bar.set_postfix(failed=failed)
    finally:
        bar.close()
    runs = assemble(out, specs, store, parquet=parquet)
    if report:
        from .report import write_report

        write_report(out)
    return runs


def _with(
    exp: expmod.Experiment, overrides: dict[str, Any] | None, replications: int | None
) -> expmod.Experiment:
    """An experiment object with ``--set`` keys and ``--replications`` applied, re-validated."""
    data = expmod.apply_overrides({"factors": dict(exp.factors)}, overrides, replications)
    fixed = {**exp.fixed, **data.get("set", {})}
    new = dataclasses.replace(
        exp, fixed=fixed, replications=data.get("replications", exp.replications)
    )
    if new.replications < 1:
        raise ConfigError(
            f"replications = {new.replications!r} is not allowed; allowed: an integer >= 1"
        )
    new.runs()  # validates every level with the overrides
    return new


def _plain(d: dict[str, Any]) -> dict[str, Any]:
    """TOML has no null: unknown provenance fields are left out."""
    return {k: v for k, v in d.items() if v is not None}


SWEEP_ENTRIES = frozenset(
    {
        "experiment.toml",
        "tuning.toml",
        "runs",
        "runs.csv",
        "timeseries.csv",
        "summary.csv",
        "summary.md",
        "paired.csv",
        "plots",
        "trials.csv",
        "holdout.csv",
        "best.toml",
    }
)
"""What a sweep or tuning directory may hold (anything else: the folder is someone's)."""

MAY_CHANGE = ("replications", "name", "provenance")
"""Experiment keys that may differ when resuming: run ids are hashes of each run's config
(more replications add runs), the name only labels the report, and runs of another model
version are told apart by the store (``allow_mixed_versions``)."""


def claim(
    out: Path, spec: dict[str, Any], name: str, what: str, may_change: tuple[str, ...] = MAY_CHANGE
) -> None:
    """Refuse ``out`` unless it is new, empty, or already holds this same ``spec`` in ``name``.

    Args:
        out: The sweep (or tuning) directory.
        spec: The resolved definition, as written to ``out / name``.
        name: ``experiment.toml`` or ``tuning.toml``.
        what: "sweep" or "tuning", for the message.
        may_change: Keys that may differ (a resumed sweep may change its replications).
    """
    import tomllib

    if str(out) == "":
        raise ConfigError("--out '' names no directory; allowed: a directory path")
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file; allowed: a directory")
    if not out.is_dir() or not any(out.iterdir()):
        return
    path = out / name
    if not path.is_file():
        extra = sorted(p.name for p in out.iterdir() if p.name not in SWEEP_ENTRIES)
        why = f"it holds {', '.join(extra[:3])}" if extra else f"it has no {name}"
        raise ConfigError(
            f"--out {out} is not a {what} directory ({why}); allowed: a new or empty "
            f"directory, or the directory of this same {what} (to resume it)"
        )
    try:
        old = tomllib.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(
            f"{path} cannot be read ({exc}); allowed: a directory whose {name} is intact"
        ) from None
    new = tomllib.loads(_toml(spec))  # the same round trip as the stored file
    diff = _first_difference(old, new, skip=may_change)
    if diff is not None:
        key, there, here = diff
        raise ConfigError(
            f"--out {out} holds a different {what}: {key} = {there} there, {here} here; "
            f"allowed: the same {what} (to resume it), or another --out"
        )


def _toml(spec: dict[str, Any]) -> str:
    import tomli_w

    return tomli_w.dumps(spec)


def _first_difference(
    old: Any, new: Any, prefix: str = "", skip: tuple[str, ...] = ()
) -> tuple[str, str, str] | None:
    """(dotted key, old value, new value) of the first difference, or None."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in [*new, *(k for k in old if k not in new)]:  # in the order of the file
            key = f"{prefix}{k}"
            if key in skip:
                continue
            if k not in old or k not in new:
                return key, _shown(old.get(k)), _shown(new.get(k))
            d = _first_difference(old[k], new[k], key + ".")
            if d is not None:
                return d
        return None
    return None if old == new else (prefix.rstrip("."), _shown(old), _shown(new))


def _shown(v: Any) -> str:
    return "(absent)" if v is None else json.dumps(v, default=str)


_SCHEDULER = re.compile(r"^(?:(?:tcp|tls|inproc|ucx|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[\w.-]+):(\d+)$")


def check_scheduler(address: str) -> None:
    """Refuse a malformed Dask scheduler address before anything runs."""
    m = _SCHEDULER.match(address)
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise ConfigError(
            f"--scheduler {address!r} is not a scheduler address; allowed: "
            "[tcp://]HOST:PORT with a port in 1..65535, e.g. tcp://10.0.0.5:8786"
        )


def _die_with_parent(parent: int) -> None:
    """Pool-worker initializer: end this worker when the driver ``parent`` dies, even by SIGKILL.

    Linux: the kernel sends SIGKILL at the parent's death (``PR_SET_PDEATHSIG``). Everywhere,
    a daemon thread also polls the parent's pid and exits when it changed (reparenting).
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the driver died before the line above ran
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def execute_all(
    todo: list[expmod.RunSpec], workers: int, scheduler: str | None, dask_local: bool
) -> Iterable[tuple[expmod.RunSpec, dict[str, Any]]]:
    """Yield (spec, record) as runs finish, on the chosen executor."""
    if not todo:
        return
    args = {s.run_id: (s.run_id, s.config.to_dict(), s.seed) for s in todo}
    by_id = {s.run_id: s for s in todo}
    if scheduler or dask_local:
        yield from _on_dask(args, by_id, workers, scheduler)
        return
    if workers < 1:
        raise ConfigError(f"workers = {workers} is out of range; allowed: an integer >= 1")
    with ProcessPoolExecutor(
        max_workers=workers, initializer=_die_with_parent, initargs=(os.getpid(),)
    ) as pool:
        pending = {pool.submit(execute, *a): rid for rid, a in args.items()}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    rid = pending.pop(fut)
                    yield by_id[rid], fut.result()
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def _on_dask(args, by_id, workers: int, scheduler: str | None):
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=max(1, workers),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
    try:
        client = Client(scheduler or cluster, timeout="10s")
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise ExternalError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    try:
        futures = {
            client.submit(execute, *a, key=f"run-{rid}", pure=False): rid for rid, a in args.items()
        }
        for fut in as_completed(futures):
            yield by_id[futures[fut]], fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


PROVENANCE_COLUMNS = ("des_swarm_version", "model_version", "git_commit", "git_dirty")
"""runs.csv's provenance columns: the code that made each run (on its worker)."""


def assemble(
    out: Path, specs: list[expmod.RunSpec], store: Store, parquet: bool = False
) -> pd.DataFrame:
    """Write runs.csv and timeseries.csv from the stored runs, one row per planned run.

    Every time-series row carries its run's ``run_id``, ``level``,
    ``replication``, ``seed`` and factor columns, so it can be grouped and
    plotted without a merge. With ``parquet``, also ``runs.parquet`` and
    ``timeseries.parquet`` (the same tables; much smaller and faster to read).
    """
    rows, series = [], []
    for spec in specs:
        rec = store.record(spec.run_id)
        made_by = (rec or {}).get("provenance") or {}
        row: dict[str, Any] = {
            "run_id": spec.run_id,
            "level": spec.level,
            "replication": spec.replication,
            "seed": spec.seed,
            "status": "missing" if rec is None else rec["status"],
            "error": "" if rec is None else rec.get("error", ""),
            **spec.factors,
            "t_max": spec.config.sim.t_max,
            "wall": None if rec is None else rec.get("wall"),
            **{c: made_by.get(c) for c in PROVENANCE_COLUMNS},
        }
        if rec is not None and rec["status"] == "ok":
            summary = dict(rec["summary"])
            summary.pop("seed", None)
            row |= summary
            ts_path = store.timeseries_path(spec.run_id)
            if ts_path.is_file():
                ts = pd.read_csv(ts_path)
                head = {
                    "run_id": spec.run_id,
                    "level": spec.level,
                    "replication": spec.replication,
                    "seed": spec.seed,
                    **spec.factors,
                }
                for k, (name, value) in enumerate(head.items()):
                    ts.insert(k, name, [value] * len(ts))
                series.append(ts)
        rows.append(row)
    runs = nullable(pd.DataFrame(rows))
    atomic_write(out / "runs.csv", lambda f: runs.to_csv(f, index=False))
    ts_all = pd.concat(series, ignore_index=True) if series else pd.DataFrame(columns=["run_id"])
    atomic_write(out / "timeseries.csv", lambda f: ts_all.to_csv(f, index=False))
    if parquet:
        for name, frame in (("runs", runs), ("timeseries", ts_all)):
            atomic_write(out / f"{name}.parquet", lambda f, fr=frame: _parquet(fr, f), binary=True)
    return runs


def _parquet(frame: pd.DataFrame, file: Any) -> None:
    """Parquet via pyarrow; a column of mixed types (a factor of numbers and labels) as text."""
    frame = frame.copy()
    for col in frame.columns:
        if frame[col].dtype == object:
            kinds = {type(v) for v in frame[col] if v is not None and v == v}
            if len(kinds) > 1:
                frame[col] = frame[col].map(lambda v: None if v is None or v != v else str(v))
    frame.to_parquet(file, engine="pyarrow", index=False)


__all__ = [
    "PROVENANCE_COLUMNS",
    "CorruptRunWarning",
    "Store",
    "assemble",
    "check_scheduler",
    "claim",
    "execute",
    "execute_all",
    "prepare",
    "sweep",
]
