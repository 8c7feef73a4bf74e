"""Figures and the replay: ``des-swarm plot`` and ``animate`` from a run directory alone."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageChops

import des_swarm as ds
from des_swarm.results import replay as replay_mod
from des_swarm.sim.replay import MODES, ReplayRecorder
from des_swarm.viz.animate import animate, frame_times
from des_swarm.viz.plotting import FIGURES, load_run, plot_run

T_MAX = 15.0


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "des_swarm", *args], cwd=cwd, capture_output=True, text=True
    )


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A short run written by the CLI, as a user would make it."""
    out = tmp_path_factory.mktemp("plot") / "run"
    proc = _cli(
        "run", "--set", f"sim.t_max={T_MAX}", "--snapshots", "5,10", "--out", str(out), "--quiet"
    )
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The same kind of run in-process, with a ReplayRecorder attached (period 0.5 s)."""
    cfg = ds.load(overrides={"sim.t_max": T_MAX, "metrics.snapshots": [5.0, 10.0]})
    sim = ds.Simulation(cfg)
    rec = ReplayRecorder(sim.env, sim.world, sim.state, sim.agents, 0.5)
    result = sim.run()
    out = tmp_path_factory.mktemp("replay") / "run"
    ds.write_run(result, out)
    arrays = rec.arrays()
    rec.save(out / "replay.npz")
    return out, arrays, result


def _check_png(path: Path, min_kb: float = 15) -> None:
    assert path.is_file(), path
    assert path.stat().st_size > min_kb * 1024, (path, path.stat().st_size)
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        rgb = im.convert("RGB")
        assert min(rgb.size) > 300
        colours = rgb.getcolors(maxcolors=1 << 20)
        assert colours is None or len(colours) > 50, f"{path.name}: {len(colours)} colours"


def test_plot_regenerates_every_figure_from_the_directory(run_dir, tmp_path):
    figs = tmp_path / "figs"
    proc = _cli("plot", str(run_dir), "--out", str(figs))
    assert proc.returncode == 0, proc.stderr
    for name in FIGURES:
        _check_png(figs / name)
        assert str(figs / name) in proc.stdout


def test_plot_defaults_to_the_run_directory_and_run_figures_survive(run_dir):
    for name in ("map.png", "snapshots.png"):  # written by des-swarm run (write_run)
        _check_png(run_dir / name)
    paths = plot_run(run_dir)
    assert [p.name for p in paths] == list(FIGURES)


def test_loader_shapes(run_dir):
    run = load_run(run_dir)
    n = run.config.agents.count
    assert run.track_p.shape == (len(run.track_t), n, 2)
    assert run.track_t[0] == 0.0 and run.track_t[-1] == pytest.approx(T_MAX)
    assert {"team", "truth", "team_t5", "team_t10"} <= set(run.maps)
    assert {"t", "coverage", "coverage_0"} <= set(run.timeseries.columns)
    assert {"t_end", "sender", "receiver", "outcome", "reason"} <= set(run.messages.columns)
    assert run.summary["sim_time"] == pytest.approx(T_MAX)


def test_plot_without_messages_and_snapshots(tmp_path):
    cfg = ds.load(overrides={"sim.t_max": 3.0, "metrics.log_messages": False})
    out = ds.write_run(ds.run(cfg), tmp_path / "quiet", figures=False)
    paths = plot_run(out)
    assert [p.name for p in paths] == ["map.png", "coverage.png", "comm_timeline.png"]
    for p in paths:
        _check_png(p, min_kb=10)


def test_plot_refuses_a_missing_directory(tmp_path):
    proc = _cli("plot", str(tmp_path / "nope"))
    assert proc.returncode == 2
    assert proc.stderr.startswith("des-swarm: error:") and len(proc.stderr.splitlines()) == 1


def _frames(path: Path) -> list[Image.Image]:
    with Image.open(path) as im:
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(im.convert("RGB"))
    return frames


def _assert_frames_differ(frames: list[Image.Image]) -> None:
    for k, (a, b) in enumerate(zip(frames, frames[1:], strict=False)):
        assert ImageChops.difference(a, b).getbbox() is not None, f"frames {k} and {k + 1} equal"


def test_animate_gif_from_tracks_and_snapshots(run_dir, tmp_path):
    out = tmp_path / "replay.gif"
    proc = _cli("animate", str(run_dir), "--out", str(out), "--speed", "10", "--quiet")
    assert proc.returncode == 0, proc.stderr
    expected = len(frame_times(T_MAX, 15, 10.0))
    assert 20 <= expected <= 25
    assert "tracks.csv + maps.npz" in proc.stdout
    frames = _frames(out)
    assert len(frames) == expected
    assert frames[0].size == (640, 720)
    _assert_frames_differ(frames)


def test_frame_times_cover_the_run():
    t = frame_times(120.0, 15, 6.0)
    assert len(t) == 301 and t[0] == 0.0 and t[-1] == 120.0
    np.testing.assert_allclose(np.diff(t), 0.4)
    t = frame_times(15.0, 15, 10.0)
    assert t[-1] == 15.0 and np.all(np.diff(t) > 0)


def test_recorder_arrays_have_the_documented_shapes(recorded):
    _, a, result = recorded
    n = result.track_p.shape[1]
    f = int(T_MAX / 0.5) + 1  # 0, 0.5, ..., 15: the run ends at t_max, a sample instant
    assert set(a) == set(replay_mod.KEYS)
    np.testing.assert_allclose(a["t"], np.arange(f) * 0.5)
    assert a["p"].shape == a["v"].shape == (f, n, 2) and a["p"].dtype == np.float32
    assert a["mode"].shape == (f, n) and a["mode"].dtype == np.int8
    assert list(a["modes"]) == list(MODES)
    assert a["offsets"].shape == (f + 1,) and a["offsets"][-1] == len(a["index"]) == len(a["value"])
    assert a["index"].dtype == np.int32 and a["value"].dtype == np.int8
    assert tuple(a["shape"]) == result.maps["team"].shape
    # The positions are those of the tracks at the same instants.
    k = np.searchsorted(result.track_t, a["t"])
    np.testing.assert_allclose(a["p"], result.track_p[k].astype(np.float32))


def test_recorder_reconstructs_the_team_map_exactly(recorded):
    out, a, _ = recorded
    with np.load(out / "maps.npz") as z:
        team, t5, t10 = z["team"], z["team_t5"], z["team_t10"]
    np.testing.assert_array_equal(replay_mod.team_map(a), team)
    saved = replay_mod.load(out / "replay.npz")
    np.testing.assert_array_equal(replay_mod.team_map(saved), team)
    maps = [m.copy() for m in replay_mod.maps(saved)]
    np.testing.assert_array_equal(maps[-1], team)
    np.testing.assert_array_equal(maps[10], t5)  # sample 10 is t = 5 s
    np.testing.assert_array_equal(maps[20], t10)
    np.testing.assert_array_equal(replay_mod.team_map(saved, 10), t5)


def test_animate_uses_the_replay(recorded, tmp_path):
    out, _, _ = recorded
    info = animate(out, tmp_path / "replay.gif", speed=10.0, progress=False)
    assert info.source == "replay.npz"
    frames = _frames(info.path)
    assert len(frames) == info.frames == len(frame_times(T_MAX, 15, 10.0))
    _assert_frames_differ(frames)


def test_animate_refuses_unknown_formats_and_mp4_without_ffmpeg(run_dir, tmp_path, monkeypatch):
    proc = _cli("animate", str(run_dir), "--out", str(tmp_path / "x.avi"), "--quiet")
    assert proc.returncode == 2 and "allowed: .gif, .mp4" in proc.stderr
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    with pytest.raises(ValueError, match="ffmpeg"):
        animate(run_dir, tmp_path / "x.mp4", progress=False)
    assert not (tmp_path / "x.mp4").exists()


@pytest.mark.skipif(os.name != "posix", reason="needs a shell script as a stand-in ffmpeg")
def test_mp4_pipes_one_raw_frame_per_frame(run_dir, tmp_path, monkeypatch):
    """With a stand-in ffmpeg that stores its stdin, the pipe carries every frame, raw RGBA."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text('#!/bin/sh\nfor last; do :; done\ncat > "$last"\n')
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    assert shutil.which("ffmpeg") == str(fake)
    info = animate(run_dir, tmp_path / "x.mp4", speed=15.0, dpi=50, progress=False)
    assert info.frames == len(frame_times(T_MAX, 15, 15.0))
    assert (tmp_path / "x.mp4").stat().st_size == info.frames * 320 * 360 * 4
