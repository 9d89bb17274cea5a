"""The example scripts run as their docstrings say: cart-pole trains a session that the
server keeps, and the plot script saves that session's learning curve as a PNG."""
import json
import os
import re
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "..", "clients", "python", "examples")
PACKAGE = os.path.join(EXAMPLES, "..")


def run(script, *args, env_endpoint=None):
    env = dict(os.environ, PYTHONPATH=PACKAGE)
    env.pop("TCRL_ENDPOINT", None)
    if env_endpoint:
        env["TCRL_ENDPOINT"] = env_endpoint
    return subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *args], capture_output=True, text=True,
                          env=env, timeout=300)


@pytest.mark.parametrize("script", ["cartpole.py", "plot_learning_curve.py"])
def test_example_has_help(script):
    shown = run(script, "--help")
    assert shown.returncode == 0 and "--endpoint" in shown.stdout


def test_cartpole_then_plot_the_learning_curve(endpoint, tmp_path):
    trained = run("cartpole.py", "--endpoint", endpoint, "--steps", "3000", "--eval-episodes", "1")
    assert trained.returncode == 1, trained.stderr  # 3000 steps do not solve it, and it says so
    found = re.search(r"session (\w{16}): not solved after 3000 steps \((\d+) episodes", trained.stdout)
    assert found, trained.stdout
    session, episodes = found.group(1), int(found.group(2))
    assert "episode 1  return" in trained.stderr
    png = tmp_path / "curve.png"
    plotted = run("plot_learning_curve.py", session, str(png), "--endpoint", endpoint)
    assert plotted.returncode == 0, plotted.stderr
    assert f"{episodes} episodes" in plotted.stdout
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_plot_says_when_there_is_nothing_to_plot(endpoint, tmp_path):
    import tcrl
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=4, action={"n": 2})
    empty = run("plot_learning_curve.py", session.id, str(tmp_path / "x.png"), "--endpoint", endpoint)
    assert empty.returncode == 1 and "no finished episodes" in empty.stderr
    unknown = run("plot_learning_curve.py", "0000000000000000", str(tmp_path / "x.png"), "--endpoint", endpoint)
    assert unknown.returncode != 0 and "unknown_session" in unknown.stderr
    # Without --endpoint it asks the server $TCRL_ENDPOINT names.
    from_env = run("plot_learning_curve.py", session.id, str(tmp_path / "x.png"), env_endpoint=endpoint)
    assert from_env.returncode == 1 and "no finished episodes" in from_env.stderr


def test_the_readme_quickstart_is_the_example_and_it_solves(endpoint):
    readme = open(os.path.join(PACKAGE, "README.md"), encoding="utf-8").read()
    shown = readme.split("```python\n", 1)[1].split("```", 1)[0]
    assert shown in open(os.path.join(EXAMPLES, "quickstart.py"), encoding="utf-8").read()
    env = dict(os.environ, PYTHONPATH=PACKAGE, TCRL_ENDPOINT=endpoint)
    ran = subprocess.run([sys.executable, os.path.join(EXAMPLES, "quickstart.py")], capture_output=True, text=True,
                         env=env, timeout=300)
    assert ran.returncode == 0, ran.stderr
    steps, last_10 = re.search(r"(\d+) steps, last 10 returns (\[.*\])", ran.stdout).groups()
    assert int(steps) < 100_000 and sum(json.loads(last_10)) / 10 > 490
