"""Every shipped TOML file loads, and every scenario file runs."""

import tomllib
from pathlib import Path

import pytest

import des_swarm as ds
from des_swarm.study import experiment, study, tuning

FILES = sorted((Path(__file__).parents[1] / "experiments").rglob("*.toml"))


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_shipped_file_loads_and_runs(path):
    data = tomllib.loads(path.read_text())
    if "parts" in data:
        assert study.load(path).parts and study.load(path, quick=True).parts
    elif "space" in data:
        assert tuning.load(path).space
    elif "factors" in data:
        assert experiment.load(path).runs()
    else:
        r = ds.run(ds.load(path, {"sim.t_max": 0.5}), seed=0)
        assert r.summary["sim_time"] == 0.5
