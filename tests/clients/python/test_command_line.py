"""python3 -m tcrl: hello, list, stats, save, close and configure from the command line."""
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

import tcrl

PACKAGE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "clients", "python")


def tcrl_command(*args):
    return subprocess.run([sys.executable, "-m", "tcrl", *args], capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, PYTHONPATH=PACKAGE))


def test_the_command_line_shows_and_manages_sessions(start_server, tmp_path):
    endpoint = start_server("--state-dir", str(tmp_path))
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="chiller")
        session.step(np.zeros(2))
        session.step(np.zeros(2), reward=1.0, terminated=True)
    hello = tcrl_command("--endpoint", endpoint, "hello")
    assert hello.returncode == 0 and json.loads(hello.stdout)["server"] == "tcrl"
    listed = json.loads(tcrl_command("--endpoint", endpoint, "list").stdout)
    assert [(s["session"], s["name"]) for s in listed] == [(session.id, "chiller")]
    assert "config" not in listed[0] and listed[0]["env_steps"] == 1  # one line's worth, not every setting
    with_settings = json.loads(tcrl_command("--endpoint", endpoint, "list", "--settings").stdout)
    assert with_settings[0]["config"]["gamma"] == "0.995"  # DQN's default
    stats = json.loads(tcrl_command("--endpoint", endpoint, "stats", session.id).stdout)["stats"]
    assert "returns" not in stats and stats["summary"]["episodes"] == 1 and stats["summary"]["last_return"] == 1.0
    assert stats["algo"] == "dqn" and stats["action"] == {"n": 2} and "gamma" in stats["config"]
    history = json.loads(tcrl_command("--endpoint", endpoint, "stats", session.id, "--history", "5").stdout)["stats"]
    assert history["returns"] == [1.0]
    assert [(e["episode"], e["return"], e["length"], e["env_steps"]) for e in history["history"]] == [(0, 1.0, 1, 1)]
    every = json.loads(tcrl_command("--endpoint", endpoint, "stats", session.id, "--returns").stdout)["stats"]
    assert every["returns"] == [1.0] and "history" not in every
    saved = json.loads(tcrl_command("--endpoint", endpoint, "save", session.id).stdout)
    assert os.path.isfile(saved["path"])
    assert tcrl_command("--endpoint", endpoint, "close", session.id).returncode == 0
    gone = tcrl_command("--endpoint", endpoint, "stats", session.id)
    assert gone.returncode == 1 and "unknown_session" in gone.stderr


def test_the_command_line_explains_itself_and_its_errors():
    shown = tcrl_command("--help")
    assert shown.returncode == 0 and "stats" in shown.stdout and "--endpoint" in shown.stdout
    assert tcrl_command("stats").returncode == 2  # no session id
    silent = tcrl_command("--endpoint", "tcp://127.0.0.1:9", "--timeout", "0.05", "--retries", "0", "list")
    assert silent.returncode == 1 and "timeout: no reply from tcp://127.0.0.1:9" in silent.stderr


def test_the_command_line_retries_as_a_client_does():
    import tcrl.__main__
    import tcrl.client
    args = tcrl.__main__.make_parser().parse_args(["hello"])
    assert (args.retries, args.timeout) == (tcrl.client.DEFAULT_RETRIES, tcrl.client.DEFAULT_TIMEOUT) == (3, 3.0)


def test_configure_steers_a_live_session_from_python_and_the_command_line(start_server, tmp_path):
    endpoint = start_server("--state-dir", str(tmp_path))
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="tc-ddpg", obs_dim=2, action={"low": [0.0], "high": [4.0]},
                                        config={"learning_starts": 10, "batch": 8})
        for t in range(30):
            session.step(np.full(2, 0.1 * t), reward=None if t == 0 else 1.0)
        # The async learner takes the 20 owed steps in its own time: wait until it has begun.
        deadline = time.monotonic() + 30
        while session.stats(last_episodes=0)["gradient_steps"] == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert session.stats(last_episodes=0)["gradient_steps"] > 0
        reply = session.configure(learning=False, noise_sigma_end=0.0, noise_decay_steps=100)
        learned = session.stats(last_episodes=0)["gradient_steps"]  # what it learned before the switch
        assert reply["learning"] is False and os.path.isfile(reply["saved"])
        assert {c["name"]: (c["from"], c["to"]) for c in reply["changes"]} == {
            "learning": ("true", "false"), "noise_sigma": ("0.1", "0.1"), "noise_sigma_end": ("none", "0"),
            "noise_decay_steps": ("10000", "100")}
        for t in range(20):
            session.step(np.full(2, 0.05 * t), reward=1.0)
        # The learner takes in the queued transitions in its own time (learning off, it still
        # stores them), and the agent's noise schedule counts only those it has taken in.
        deadline = time.monotonic() + 30
        while session.stats(last_episodes=0)["replay_size"] < 49 and time.monotonic() < deadline:
            time.sleep(0.01)
        frozen = session.stats(last_episodes=0)
        assert frozen["replay_size"] == 49  # 29 + 20 transitions
        assert frozen["gradient_steps"] == learned and frozen["learning"] is False
        assert frozen["noise_scale"] < 0.2  # 0.1 half-ranges of 2, decaying
        with pytest.raises(tcrl.BadField, match="critic_hidden cannot change on a live session"):
            session.configure(critic_hidden=[32])
        with pytest.raises(ValueError, match="at least one setting"):
            session.configure()

    done = tcrl_command("--endpoint", endpoint, "configure", session.id, "learning=true", "critic_lr=5e-4")
    assert done.returncode == 0, done.stderr
    changes = {c["name"]: c["to"] for c in json.loads(done.stdout)["changes"]}
    assert changes == {"learning": "true", "critic_lr": "5e-04"}
    stats = json.loads(tcrl_command("--endpoint", endpoint, "stats", session.id).stdout)["stats"]
    assert stats["learning"] is True and stats["config"]["critic_lr"] == "5e-04" and len(stats["configured"]) == 2
    refused = tcrl_command("--endpoint", endpoint, "configure", session.id, "replay_capacity=10")
    assert refused.returncode == 1 and "replay_capacity cannot change on a live session" in refused.stderr
    usage = tcrl_command("--endpoint", endpoint, "configure", session.id, "learning")
    assert usage.returncode == 1 and "expected KEY=VALUE" in usage.stderr
