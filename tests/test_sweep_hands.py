"""What a researcher reaches for: --set and --replications, ds.sweep, provenance, model
versions on resume, the sweep time series with its factors, Parquet, shipped names."""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import des_swarm as ds
from des_swarm import catalog, provenance
from des_swarm.config import ConfigError
from des_swarm.study import experiment
from des_swarm.study import sweep as sweep_mod
from des_swarm.study.sweep import PROVENANCE_COLUMNS

ROOT = Path(__file__).parents[1]

TINY = """
replications = 3
[set]
"sim.t_max" = 30.0
[factors]
"radio.range" = [40.0, 0.0]
"""


def _exp(tmp_path):
    path = tmp_path / "exp.toml"
    path.write_text(TINY)
    return path


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "des_swarm", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


def test_cli_set_and_replications_shrink_a_sweep_and_are_recorded(tmp_path):
    out = tmp_path / "out"
    args = ["--out", out, "--quiet", "--workers", "1", "--set", "sim.t_max=1.5"]
    args += ["--set", "agents.count=2", "--replications", "1"]
    proc = _cli("sweep", _exp(tmp_path), *args)
    assert proc.returncode == 0, proc.stderr
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 2 and set(runs["t_max"]) == {1.5} and set(runs["n_agents"]) == {2}
    resolved = tomllib.loads((out / "experiment.toml").read_text())
    assert resolved["replications"] == 1
    assert resolved["set"]["sim.t_max"] == 1.5 and resolved["set"]["agents.count"] == 2
    assert resolved["provenance"]["model_version"] == provenance.MODEL_VERSION


@pytest.mark.parametrize(
    "args, words",
    [
        (["--set", "radio.range=10"], ["radio.range", "factor"]),
        (["--set", "sim.t_max=-1"], ["sim.t_max", "-1"]),
        (["--set", "nonsense"], ["KEY=VALUE"]),
        (["--replications", "0"], ["--replications", ">= 1"]),
    ],
)
def test_bad_overrides_are_refused_by_name(tmp_path, args, words):
    proc = _cli("sweep", _exp(tmp_path), "--out", tmp_path / "o", "--quiet", *args)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    for w in words:
        assert w in proc.stderr
    assert not (tmp_path / "o" / "runs.csv").exists()


def test_python_sweep_returns_nullable_runs_with_provenance(tmp_path):
    runs = ds.sweep(_exp(tmp_path), out=tmp_path / "o", workers=1, progress=False,
                    overrides={"sim.t_max": 1.0}, replications=2, parquet=True)  # fmt: skip
    assert isinstance(runs, pd.DataFrame) and len(runs) == 4
    assert str(runs["time_to_coverage_99"].dtype) == "Float64"  # never reached: <NA>
    assert runs["time_to_coverage_99"].isna().all() and runs["seed"].dtype == "Int64"
    for col in PROVENANCE_COLUMNS:
        assert col in runs.columns
    assert (runs["model_version"] == provenance.MODEL_VERSION).all()
    assert (runs["des_swarm_version"] == ds.__version__).all()
    on_disk = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    assert list(on_disk["run_id"]) == list(runs["run_id"])
    ts_csv = pd.read_csv(tmp_path / "o" / "timeseries.csv")
    ts_pq = pd.read_parquet(tmp_path / "o" / "timeseries.parquet")
    assert len(ts_csv) == len(ts_pq) and list(ts_csv.columns) == list(ts_pq.columns)
    # the time series carries the level and the factors: no merge with runs.csv needed
    assert list(ts_csv.columns[:5]) == ["run_id", "level", "replication", "seed", "radio.range"]
    merged = ts_csv.merge(runs[["run_id", "level"]].astype(str), on="run_id", suffixes=("", "_r"))
    assert (merged["level"] == merged["level_r"]).all()


def test_run_id_depends_on_the_model_version(monkeypatch):
    cfg = ds.load(None, {"sim.t_max": 1.0})
    before = experiment.run_id(cfg)
    monkeypatch.setattr(experiment, "MODEL_VERSION", provenance.MODEL_VERSION + 1)
    assert experiment.run_id(cfg) != before
    assert experiment.config_hash(cfg) == experiment.config_hash(cfg.replace({}))


def test_resume_after_a_model_change_reruns_unless_mixing_is_allowed(tmp_path, monkeypatch):
    path, out = _exp(tmp_path), tmp_path / "o"
    kw = {"workers": 1, "progress": False, "report": False, "overrides": {"sim.t_max": 1.0}}
    first = sweep_mod.sweep(path, out, replications=1, **kw)
    assert (first["status"] == "ok").all()
    monkeypatch.setattr(experiment, "MODEL_VERSION", provenance.MODEL_VERSION + 1)
    monkeypatch.setattr(sweep_mod, "MODEL_VERSION", provenance.MODEL_VERSION + 1)
    calls = []
    real = sweep_mod.execute_all
    monkeypatch.setattr(
        sweep_mod, "execute_all", lambda todo, *a: calls.append(len(todo)) or real(todo, *a)
    )
    with pytest.warns(UserWarning, match="reusing 2 of model version"):
        mixed = sweep_mod.sweep(path, out, replications=1, allow_mixed_versions=True, **kw)
    assert calls == [0]  # nothing rerun
    assert set(mixed["run_id"]) != set(first["run_id"])  # new ids, old results
    assert list(mixed["coverage"]) == list(first["coverage"])
    calls.clear()
    with pytest.warns(UserWarning, match="not reused"):
        fresh = sweep_mod.sweep(path, out, replications=1, **kw)
    assert calls == [2]  # rerun under the new model version
    assert (fresh["status"] == "ok").all()


def test_write_run_records_provenance(tmp_path):
    r = ds.run(ds.load(None, {"sim.t_max": 1.0}), seed=0)
    ds.write_run(r, tmp_path / "run", figures=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["provenance"]["model_version"] == provenance.MODEL_VERSION
    text = (tmp_path / "run" / "config.toml").read_text()
    assert text.startswith("# made by des_swarm ")
    assert ds.load(tmp_path / "run" / "config.toml").to_dict() == r.config.to_dict()


def test_version_flag():
    proc = _cli("--version")
    assert proc.returncode == 0 and proc.stdout.startswith(f"des_swarm {ds.__version__}")
    assert f"model version {provenance.MODEL_VERSION}" in proc.stdout


def test_every_experiment_file_is_shipped_by_name():
    """experiments/ is the package data (one copy: des_swarm/experiments is a symlink to it)."""
    assert catalog.root().resolve() == (ROOT / "experiments").resolve()
    files = {p.stem for p in (ROOT / "experiments").glob("*.toml")}
    files |= {p.stem for p in (ROOT / "experiments" / "scenarios").glob("*.toml")}
    shipped = {n for kind in catalog.KINDS for n in catalog.names(kind)}
    assert shipped == files
    assert "comm_degradation" in catalog.names("experiment")
    assert "tune_recalculation" in catalog.names("tuning")
    assert {"paper", "crowded"} <= set(catalog.names("scenario"))
    assert ds.load().to_dict() == ds.load(catalog.resolve("paper", "scenario")).to_dict()


def test_names_work_from_anywhere(tmp_path):
    proc = _cli("run", "crowded", "--set", "sim.t_max=0.5", "--out", tmp_path / "r",
                "--quiet", "--no-figures", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert experiment.load("loss").name == "loss"
    with pytest.raises(ConfigError, match="comm_degradation"):
        experiment.load("no_such_experiment")


def test_nullable_frames():
    r = ds.run(ds.load(None, {"sim.t_max": 2.0}), seed=0)
    s = ds.summary_frame(r)
    assert str(s["time_to_coverage_100"].dtype) == "Float64" and s["time_to_coverage_100"].isna()[0]
    assert s["n_agents"].dtype == "Int64" and s["completed"].dtype == "boolean"
    assert all(dt != np.dtype(object) for dt in ds.timeseries_frame(r).dtypes)
    m = ds.messages_frame(r)
    assert list(m.columns[-2:]) == ["part", "parts"] and m["latency"].dtype == "Float64"
    assert np.all(ds.events_frame(r).columns == ["t", "agent", "kind", "obstacle", "detail"])
