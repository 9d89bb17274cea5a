"""CURVE through the real executables and the Python package: keys made by tcrl-keygen or
by pyzmq work on either side; only authorized keys connect; sessions belong to their
creator, also after a restart; SIGHUP re-reads the keys; the command line takes the keys;
binding beyond loopback without CURVE is warned about."""
import json
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
import zmq.auth

import tcrl
from conftest import executable, launch_server, stop_server
from test_command_line import tcrl_command


@pytest.fixture
def keys(tmp_path):
    """A server pair made by tcrl-keygen; alice (tcrl-keygen) and bob (pyzmq) authorized;
    carol (pyzmq) made but not authorized."""
    server_dir, authorized, unknown = tmp_path / "server", tmp_path / "authorized", tmp_path / "unknown"
    made = subprocess.run([executable("tcrl-keygen"), str(server_dir), "server"], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    subprocess.run([executable("tcrl-keygen"), str(authorized), "alice"], check=True, capture_output=True)
    zmq.auth.create_certificates(str(authorized), "bob")
    unknown.mkdir()
    zmq.auth.create_certificates(str(unknown), "carol")
    return tmp_path


def curve_flags(keys, state_dir):
    return ["--curve-secret-key", str(keys / "server" / "server.key_secret"),
            "--authorized-keys", str(keys / "authorized"), "--state-dir", str(state_dir), "--learner", "sync"]


def client(endpoint, keys, name, where="authorized", **options):
    return tcrl.Client(endpoint, server_key=keys / "server" / "server.key",
                       client_key=keys / where / f"{name}.key_secret", **options)


def train(session, steps):
    session.step(np.zeros(4), reset=True)
    for i in range(steps):
        session.step(np.full(4, 0.01 * i), reward=1.0)


def test_tcrl_keygen_writes_what_pyzmq_reads(keys):
    public, secret = zmq.auth.load_certificate(str(keys / "authorized" / "alice.key_secret"))
    assert len(public) == 40 and len(secret) == 40
    assert zmq.auth.load_certificate(str(keys / "authorized" / "alice.key")) == (public, None)
    assert oct(os.stat(keys / "authorized" / "alice.key_secret").st_mode & 0o777) == "0o600"
    again = subprocess.run([executable("tcrl-keygen"), str(keys / "authorized"), "alice"], capture_output=True,
                           text=True)
    assert again.returncode == 1 and "already exists" in again.stderr
    assert zmq.auth.load_certificate(str(keys / "authorized" / "alice.key_secret")) == (public, secret)


def test_only_authorized_keys_connect_and_each_sees_its_own_sessions(keys, tmp_path):
    server, endpoint = launch_server(*curve_flags(keys, tmp_path / "state"))
    try:
        with client(endpoint, keys, "alice") as alice, client(endpoint, keys, "bob") as bob:
            hello = alice.hello()
            assert hello["curve"] is True and hello["client"]["name"] == "alice"
            mine = alice.create_session(algo="dqn", obs_dim=4, action={"n": 2}, config={"learning_starts": 16, "batch": 8})
            train(mine, 40)
            assert mine.stats()["gradient_steps"] > 0
            theirs = bob.create_session(algo="dqn", obs_dim=4, action={"n": 2})  # pyzmq's key serves as well
            assert [s["session"] for s in alice.list()] == [mine.id]
            assert [s["session"] for s in bob.list()] == [theirs.id]
            with pytest.raises(tcrl.Unauthorized, match="belongs to another client key"):
                bob.request("stats", session=mine.id)
            with pytest.raises(tcrl.Unauthorized):
                bob.request("close", session=mine.id)
            assert mine.stats()["env_steps"] == 40
        with pytest.raises(tcrl.Refused, match="refused this client's CURVE key"):
            client(endpoint, keys, "carol", where="unknown", timeout=2, retries=0).hello()
        with pytest.raises(tcrl.Refused):
            tcrl.Client(endpoint, timeout=2, retries=0).hello()
    finally:
        stop_server(server)


def test_ownership_survives_a_restart_and_sighup_admits_new_keys(keys, tmp_path):
    state = tmp_path / "state"
    server, endpoint = launch_server(*curve_flags(keys, state))
    with client(endpoint, keys, "alice") as alice:
        session = alice.create_session(algo="dqn", obs_dim=4, action={"n": 2})
        train(session, 5)
    stop_server(server)

    server, endpoint = launch_server(*curve_flags(keys, state), endpoint=endpoint)
    try:
        with client(endpoint, keys, "alice") as alice, client(endpoint, keys, "bob") as bob:
            assert [s["session"] for s in alice.list()] == [session.id]
            assert bob.list() == []
            with pytest.raises(tcrl.Unauthorized):
                bob.request("stats", session=session.id)
            assert alice.session(session.id).stats()["env_steps"] == 5

        shutil.copy(keys / "unknown" / "carol.key", keys / "authorized" / "carol.key")
        server.send_signal(signal.SIGHUP)
        deadline = time.monotonic() + 20  # until the server has re-read its keys
        while True:
            try:
                with client(endpoint, keys, "carol", where="unknown", timeout=2, retries=0) as carol:
                    assert carol.hello()["client"]["name"] == "carol"
                    assert carol.list() == []
                break
            except tcrl.Refused:
                assert time.monotonic() < deadline, "SIGHUP did not admit carol's new key"
    finally:
        stop_server(server)


def test_the_command_line_takes_the_keys(keys, tmp_path):
    server, endpoint = launch_server(*curve_flags(keys, tmp_path / "state"))
    try:
        with client(endpoint, keys, "alice") as alice:
            session = alice.create_session(algo="dqn", obs_dim=2, action={"n": 2}, name="chiller")
        as_bob = ["--endpoint", endpoint, "--server-key", str(keys / "server" / "server.key"),
                  "--client-key", str(keys / "authorized" / "bob.key_secret")]
        assert json.loads(tcrl_command(*as_bob, "list").stdout) == []
        refused = tcrl_command(*as_bob, "stats", session.id)
        assert refused.returncode == 1 and "unauthorized" in refused.stderr
        no_secret = tcrl_command("--endpoint", endpoint, "--server-key", str(keys / "server" / "server.key"),
                                 "--client-key", str(keys / "authorized" / "bob.key"), "list")
        assert no_secret.returncode == 1 and "holds no secret-key" in no_secret.stderr
    finally:
        stop_server(server)


def test_binding_beyond_loopback_without_curve_is_warned_about(keys, tmp_path):
    def first_lines(*flags):
        server = subprocess.Popen([executable("tcrl-server"), "--log-level", "warn", *flags],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = server.stdout.readline()
        assert line.startswith("tcrl-server listening on"), line
        server.send_signal(signal.SIGTERM)
        _, err = server.communicate(timeout=20)
        assert server.returncode == 0, err
        return err

    assert "reachable from other machines without CURVE" in first_lines("--endpoint", "tcp://0.0.0.0:*")
    assert "without CURVE" not in first_lines("--endpoint", "tcp://127.0.0.1:*")
    assert "without CURVE" not in first_lines("--endpoint", "tcp://0.0.0.0:*", *curve_flags(keys, tmp_path / "s"))
