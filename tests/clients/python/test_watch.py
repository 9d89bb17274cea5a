"""tcrl watch in a real terminal (tmux): it shows every session and redraws as they
train, and Ctrl-C ends it cleanly."""
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

import tcrl
from test_command_line import PACKAGE
from tcrl.watch import sparkline

TMUX = shutil.which("tmux")


def test_a_sparkline_shows_the_shape_of_the_returns():
    assert sparkline([1, 2, 3, 4, 5, 6, 7, 8], width=8) == "▁▂▃▄▅▆▇█"
    assert len(sparkline(list(range(100)), width=24)) == 24
    assert sparkline([]) == "" and sparkline([3.0, 3.0]) == "▅▅"


def pane(tmux, name):
    return subprocess.run([*tmux, "capture-pane", "-p", "-t", name], capture_output=True, text=True).stdout


def wait_for(condition, what, seconds=30):
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.1)


def drive(session, episodes):
    for e in range(episodes):
        session.step(np.zeros(2), reset=True)
        session.step(np.ones(2), reward=float(e), terminated=True)


def test_a_frozen_session_shows_its_learning_off(endpoint):
    from tcrl.watch import HEADER, session_rows
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="ahu")
        drive(session, 2)
        column = HEADER.index("grad/s")
        assert session_rows(client)[0][column] == "0"
        session.configure(learning=False)
        assert session_rows(client)[0][column] == "off"


@pytest.mark.skipif(TMUX is None, reason="tmux is not installed (scripts/setup.sh installs it): the terminal test "
                    "of tcrl watch needs it")
def test_watch_redraws_as_sessions_train_and_stops_at_ctrl_c(endpoint, tmp_path):
    tmux = [TMUX, "-L", f"tcrl-test-{os.getpid()}", "-f", "/dev/null"]
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="chiller-7")
        drive(session, 3)
        name = "watch"
        command = f"env PYTHONPATH={PACKAGE} {sys.executable} -m tcrl --endpoint {endpoint} watch --interval 0.2"
        subprocess.run([*tmux, "new-session", "-d", "-s", name, "-x", "220", "-y", "20", command], check=True)
        try:
            wait_for(lambda: "chiller-7" in pane(tmux, name) and session.id in pane(tmux, name),
                     "watch never showed the session")
            row = next(line for line in pane(tmux, name).splitlines() if "chiller-7" in line)
            assert " 3 " in row and "dqn" in row, row  # three env steps
            drive(session, 4)
            wait_for(lambda: any("chiller-7" in line and " 7 " in line for line in pane(tmux, name).splitlines()),
                     "watch did not redraw the new env steps")
            subprocess.run([*tmux, "send-keys", "-t", name, "C-c"], check=True)
            wait_for(lambda: subprocess.run([*tmux, "has-session", "-t", name], capture_output=True).returncode != 0,
                     "watch did not stop at Ctrl-C", seconds=10)
        finally:
            subprocess.run([*tmux, "kill-server"], capture_output=True)


def test_watch_shows_how_inputs_are_scaled_and_what_a_session_said_of_them(endpoint):
    from tcrl.watch import HEADER, render, session_rows
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="heat-pump",
                                        config={"learning_starts": 4, "batch": 2})
        column = HEADER.index("inputs")
        session.step(np.array([2e4, 0.0]), reset=True)
        assert session_rows(client)[0][column] == "running warm-up"
        with pytest.warns(tcrl.InputWarning):
            for k in range(4):
                session.step(np.array([2e4 + k, 0.0]), reward=1.0)
        rows = session_rows(client)
        assert rows[0][column] == "running!"
        assert "! heat-pump: observation 0 reached" in render("tcp://x", rows)


def test_the_active_session_comes_first_an_idle_one_shows_no_rate_and_rows_fit_80_columns(endpoint):
    from tcrl.watch import HEADER, IDLE_SECONDS, render, session_rows
    with tcrl.Client(endpoint) as client:
        old = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="boiler-with-a-long-name")
        drive(old, 2)
        new = client.create_session(algo="tc-hybrid", obs_dim=2, action={"n": 2, "low": [0.0], "high": [1.0]},
                                    name="chiller")
        drive(new, 2)
        rows = session_rows(client)
        assert [r[0] for r in rows] == ["chiller", "boiler-with-a-long-name"]
        later = session_rows(client, now=time.time() + IDLE_SECONDS + 5)
        assert {r[HEADER.index("env/s")] for r in later} == {"0"}
        screen = render("tcp://127.0.0.1:5555", rows, width=80)
        table = screen.splitlines()[2:]
        assert all(len(line) <= 80 for line in table), screen
        assert table[0].split()[:4] == ["name", "algo", "env", "steps"] and "mean100" in table[0]
        wide = render("tcp://127.0.0.1:5555", rows, width=250).splitlines()[2]
        assert all(column in wide for column in HEADER)


def test_watch_shows_what_the_guard_rails_did_and_the_applied_actions(endpoint):
    from tcrl.watch import HEADER, session_rows
    with tcrl.Client(endpoint) as client:
        guarded = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="guarded",
                                        guards={"safe_ranges": [{"obs": 0, "low": -1.0, "high": 1.0}]})
        guarded.step([0.0, 0.0], reset=True)
        assert guarded.step([5.0, 0.0], reward=0.0).fallback  # outside: the plant's controller acts
        guarded.step([0.0, 0.0], reward=0.0, applied_action=1)
        plain = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="plain")
        drive(plain, 1)
        cells = {row[0]: row[HEADER.index("guards / applied")] for row in session_rows(client)}
        assert cells["guarded"].startswith("clip 0 hold 0 fallback 1; applied 1 (")
        assert cells["plain"] == ""


def test_watch_shows_the_kept_best_policy_starred_while_it_acts(endpoint):
    from tcrl.watch import HEADER, session_rows
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="kept")
        best = lambda: {row[0]: row[HEADER.index("best eval")] for row in session_rows(client)}["kept"]
        assert best() == ""
        session.step([0.0, 0.0], reset=True, evaluation=1)
        session.step([0.0, 0.0], reward=4.3, terminated=True)
        assert best() == "4.3"
        session.rollback("acting")
        assert best() == "4.3 *"
