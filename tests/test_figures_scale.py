"""Figures that scale: a compact key past 10 agents, per-agent panels only when asked,
aggregated radio traffic; plain progress lines in logs."""

import io

import numpy as np
import pytest
from PIL import Image

import des_swarm as ds
from des_swarm.viz import animate as animate_mod
from des_swarm.viz import plotting, style


@pytest.fixture(scope="module")
def team12(tmp_path_factory):
    cfg = ds.load(
        ds.catalog.resolve("large", "scenario"),
        {"agents.count": 12, "sim.t_max": 1.0, "metrics.replay_period": 0.5},
    )
    out = tmp_path_factory.mktemp("team12")
    ds.write_run(ds.run(cfg, seed=0), out, figures=False)
    return plotting.load_run(out)


def _png(draw, *args, **kwargs):
    buf = io.BytesIO()
    draw(*args, buf, **kwargs)
    buf.seek(0)
    return Image.open(buf)


def _axes_count(monkeypatch, draw, *args, **kwargs):
    figures = []
    real = plotting.new_figure

    def spy(*a, **k):
        figures.append(real(*a, **k))
        return figures[-1]

    monkeypatch.setattr(plotting, "new_figure", spy)
    draw(*args, io.BytesIO(), **kwargs)
    return figures[-1]


def test_large_team_map_keeps_its_size_and_has_a_colour_bar(team12, monkeypatch):
    fig = _axes_count(monkeypatch, plotting.plot_map, team12)
    assert len(fig.axes) == 2  # the team map and the colour bar: no per-agent panels
    assert "agent (0-11)" in fig.axes[1].get_ylabel()
    (legend,) = fig.legends
    assert len(legend.get_texts()) == 4  # cells and "agent now", not one entry per agent
    width, height = _png(plotting.plot_map, team12).size
    assert width < 1000 and height < 1000


def test_agent_panels_on_request(team12, monkeypatch):
    fig = _axes_count(monkeypatch, plotting.plot_map, team12, agent_panels=True)
    assert len(fig.axes) == 1 + 12 + 1


def test_small_team_keeps_panels_and_legend(tmp_path, monkeypatch):
    r = ds.run(ds.load(None, {"sim.t_max": 1.0}), seed=0)
    fig = _axes_count(monkeypatch, plotting.plot_map, plotting.as_run(r))
    assert len(fig.axes) == 1 + 3
    assert [t.get_text() for t in fig.legends[0].get_texts()][3:6] == [
        "agent 0",
        "agent 1",
        "agent 2",
    ]


def test_comm_timeline_aggregates_a_large_team(team12, monkeypatch):
    fig = _axes_count(monkeypatch, plotting.plot_comm_timeline, team12)
    assert len(fig.axes) == 3  # team traffic, who sent (heat map), its colour bar
    assert fig.axes[0].get_ylabel().startswith("team (12)")


def test_agent_colours_past_the_key_limit():
    assert style.agent_colours(3) == [style.agent_style(i)["color"] for i in range(3)]
    many = style.agent_colours(100)
    assert len(many) == 100 and len({tuple(np.round(c, 6)) for c in many}) == 100


class _Log(io.StringIO):
    def isatty(self):
        return False


def test_progress_in_a_log_is_plain_lines():
    log = _Log()
    times = np.arange(20.0)
    assert list(animate_mod._progress(times, True, log)) == list(times)
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and lines[-1] == "frames 20/20 (100 %)"
    assert 5 <= len(lines) <= 10
    quiet = _Log()
    list(animate_mod._progress(times, False, quiet))
    assert quiet.getvalue() == ""
