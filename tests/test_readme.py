"""The README cannot rot: its Python example runs and its key table is complete."""

import re
from pathlib import Path

from des_swarm.config import reference

README = (Path(__file__).parents[1] / "README.md").read_text()


def test_python_example_runs(tmp_path, monkeypatch):
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "runs/api-example/summary.json").is_file()


def test_every_config_key_is_documented():
    for key, _, _ in reference():
        assert f"`{key}`" in README, key


def test_setup_is_two_commands_and_ci_runs_the_test_command():
    block = re.search(r"## Set-up.*?```sh\n(.*?)```", README, re.S).group(1)
    lines = [line.split("#")[0].strip() for line in block.strip().splitlines()]
    assert len(lines) == 2 and "des-swarm run" in lines[0]
    ci = (Path(__file__).parents[1] / ".ci/run").read_text()
    assert lines[1] in ci
