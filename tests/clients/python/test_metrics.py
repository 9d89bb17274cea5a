"""tcrl-server --metrics-endpoint: a scrape while clients train shows every series, and a
session's values equal what stats reports; Debian's Prometheus server scrapes it and
answers a query for one series through its HTTP API."""
import json
import os
import shutil
import socket
import subprocess
import threading
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

import tcrl
from conftest import executable, stop_server

PROMETHEUS = shutil.which("prometheus") or ("/usr/bin/prometheus" if os.access("/usr/bin/prometheus", os.X_OK) else None)


def launch(*flags):
    """A server with metrics on a free port: the process, its endpoint and the metrics URL."""
    server = subprocess.Popen([executable("tcrl-server"), "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                               "--metrics-endpoint", "127.0.0.1:0", *flags], stdout=subprocess.PIPE, text=True)
    endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    url = server.stdout.readline().strip()
    assert url.startswith("tcrl-server metrics on http://127.0.0.1:"), url
    return server, endpoint, url.rsplit(" ", 1)[-1]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def scrape(url):
    """{(name, frozenset(labels)): value} of every sample in the exposition text."""
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200
        text = response.read().decode()
    samples = {}
    for line in text.splitlines():
        if not line or line.startswith("#"):
            continue
        head, value = line.rsplit(" ", 1)
        name, _, labels = head.partition("{")
        pairs = frozenset(tuple(p.split("=", 1)) for p in labels.rstrip("}").replace('"', "").split(",") if p)
        samples[(name, pairs)] = float(value)
    return samples


def series(samples, metric, **labels):
    wanted = set(labels.items())
    return [v for (n, ls), v in samples.items() if n == metric and wanted <= set(ls)]


def drive(session, steps, seed):
    rng = np.random.default_rng(seed)
    session.step(rng.uniform(-1, 1, 4), reset=True)
    for t in range(steps):
        session.step(rng.uniform(-1, 1, 4), reward=1.0, terminated=(t % 20 == 19))
        if t % 20 == 19:
            session.step(rng.uniform(-1, 1, 4), reset=True)


def test_a_scrape_while_clients_train_matches_stats():
    server, endpoint, url = launch("--learner", "sync")
    try:
        with tcrl.Client(endpoint) as client:
            config = {"learning_starts": 50, "batch": 16}
            a = client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, config=config, name="chiller")
            b = client.create_session(algo="dqn", obs_dim=4, action={"n": 2}, config=config, name="pump")
            trainer = threading.Thread(target=drive, args=(b, 400, 2))
            trainer.start()
            during = []
            while trainer.is_alive():  # scrapes race the other client's steps: nothing may break
                during.append(series(scrape(url), "tcrl_env_steps_total", session=b.id))
            trainer.join()
            assert during and all(len(s) == 1 for s in during)
            assert [s[0] for s in during] == sorted(s[0] for s in during)  # never backwards
            drive(a, 300, 1)

            samples = scrape(url)
            for s in (a, b):
                stats = s.stats()
                labels = {"session": s.id, "algo": s.algo, "name": s.name}
                assert series(samples, "tcrl_env_steps_total", **labels) == [stats["env_steps"]]
                assert series(samples, "tcrl_gradient_steps_total", **labels) == [stats["gradient_steps"]]
                assert series(samples, "tcrl_episodes_total", **labels) == [stats["episodes"]]
                assert series(samples, "tcrl_episode_return", **labels) == [stats["returns"][-1]]
                assert series(samples, "tcrl_episode_return_mean100", **labels) == [
                    pytest.approx(np.mean(stats["returns"][-100:]))]
                assert series(samples, "tcrl_target_updates_total", **labels) == [stats["target_updates"]]
                assert series(samples, "tcrl_replay_size", **labels) == [stats["replay_size"]]
                assert series(samples, "tcrl_td_loss", **labels) == [pytest.approx(stats["td_loss"])]
                assert series(samples, "tcrl_learner_lag", **labels) == [0]
                assert series(samples, "tcrl_learning", **labels) == [1]
                assert stats["td_loss"] > 0 and stats["gradient_steps"] > 0
            assert series(samples, "tcrl_sessions") == [2]
            assert series(samples, "tcrl_actor_streams") == [2]
            assert series(samples, "tcrl_requests_total", op="step", code="ok")[0] >= 700
            assert series(samples, "tcrl_requests_total", op="create", code="ok") == [2]
            assert series(samples, "tcrl_request_duration_seconds_bucket", op="step", le="+Inf")[0] >= 700
            assert series(samples, "process_resident_memory_bytes")[0] > 1e6

            b.configure(learning=False)
            assert series(scrape(url), "tcrl_learning", session=b.id) == [0]
            assert series(scrape(url), "tcrl_learning", session=a.id) == [1]

            with pytest.raises(tcrl.UnknownSession):
                client.request("stats", session="0000000000000000")
            assert series(scrape(url), "tcrl_requests_total", op="stats", code="unknown_session") == [1]
            a.close()
            assert series(scrape(url), "tcrl_env_steps_total", session=a.id) == []  # gone with its session
    finally:
        stop_server(server)


def test_idle_and_slow_connections_do_not_blind_the_metrics_endpoint():
    server, _, url = launch()
    host, port = url.split("//", 1)[1].split("/", 1)[0].rsplit(":", 1)
    idle = [socket.create_connection((host, int(port))) for _ in range(80)]  # connect, send nothing
    slow = socket.create_connection((host, int(port)))
    slow.sendall(b"GET /metr")  # a request that never ends
    try:
        # Scraped while those wait: every scrape answered at once (with civetweb's workers,
        # 40 idle connections made a scrape take 9 s, and 80 made it time out).
        started = time.monotonic()
        for _ in range(10):
            assert series(scrape(url), "tcrl_sessions") == [0.0]
        assert time.monotonic() - started < 5
        # An address holds 8 at most: the oldest idle ones made room, and were counted.
        assert series(scrape(url), "tcrl_metrics_connections_closed_total")[0] >= 80 - 8
        # The slow one is cut after the request timeout (5 s), well inside 15 s.
        slow.settimeout(15)
        while slow.recv(4096):
            pass
    finally:
        for s in idle + [slow]:
            s.close()
        stop_server(server)


def test_a_token_guards_the_endpoint_and_sessions_can_be_left_out(tmp_path):
    token = tmp_path / "metrics.token"
    token.write_text("s3cret-token\n")
    server, endpoint, url = launch("--metrics-token-file", str(token), "--metrics-sessions", "false")
    try:
        with tcrl.Client(endpoint) as client:
            session = client.create_session(algo="dqn", obs_dim=4, action={"n": 2}, name="north-wing")
            drive(session, 30, 4)
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(url, timeout=10)
        assert refused.value.code == 401
        wrong = urllib.request.Request(url, headers={"Authorization": "Bearer s3cret-tokeN"})
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(wrong, timeout=10)
        right = urllib.request.Request(url, headers={"Authorization": "Bearer s3cret-token"})
        with urllib.request.urlopen(right, timeout=10) as response:
            text = response.read().decode()
        assert "tcrl_sessions 1" in text and "tcrl_actor_streams 1" in text
        assert session.id not in text and "north-wing" not in text and "tcrl_env_steps_total" not in text, text
    finally:
        stop_server(server)
    empty = tmp_path / "empty.token"
    empty.write_text("\n")
    refused = subprocess.run([executable("tcrl-server"), "--endpoint", "tcp://127.0.0.1:*", "--metrics-endpoint",
                              "127.0.0.1:0", "--metrics-token-file", str(empty)], capture_output=True, text=True,
                             timeout=20)
    assert refused.returncode == 1 and "the token) is empty" in refused.stderr, refused.stderr


def test_a_bad_metrics_endpoint_is_a_clear_error():
    taken = subprocess.run([executable("tcrl-server"), "--endpoint", "tcp://127.0.0.1:*", "--metrics-endpoint",
                            "256.1.1.1:80"], capture_output=True, text=True, timeout=20)
    assert taken.returncode == 1 and "cannot serve metrics on 256.1.1.1:80" in taken.stderr, taken.stderr


@pytest.mark.skipif(PROMETHEUS is None, reason="Debian's prometheus package is not installed (scripts/setup.sh "
                    "installs it): the Prometheus server integration test needs /usr/bin/prometheus")
def test_prometheus_scrapes_the_server_and_answers_a_query(tmp_path):
    server, endpoint, url = launch("--learner", "sync")
    prometheus = None
    try:
        with tcrl.Client(endpoint) as client:
            session = client.create_session(algo="dqn", obs_dim=4, action={"n": 2}, name="ahu")
            drive(session, 120, 3)
            steps = session.stats()["env_steps"]
        target = url.split("//", 1)[1].split("/", 1)[0]
        (tmp_path / "prometheus.yml").write_text(
            "global: {scrape_interval: 1s, evaluation_interval: 1s}\n"
            f"scrape_configs:\n  - job_name: tcrl\n    static_configs: [{{targets: ['{target}']}}]\n")
        address = f"127.0.0.1:{free_port()}"
        prometheus = subprocess.Popen([PROMETHEUS, f"--config.file={tmp_path / 'prometheus.yml'}",
                                       f"--storage.tsdb.path={tmp_path / 'data'}", f"--web.listen-address={address}"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        for line in prometheus.stderr:  # until it is ready to answer queries
            if "Server is ready to receive web requests" in line:
                break
        else:
            pytest.fail("prometheus stopped before it was ready")
        threading.Thread(target=prometheus.stderr.read, daemon=True).start()  # keep its log flowing
        query = f"http://{address}/api/v1/query?query=tcrl_env_steps_total%7Bsession%3D%22{session.id}%22%7D"
        deadline = time.monotonic() + 60
        result = []
        while not result:  # until its first scrape has landed
            assert time.monotonic() < deadline, "prometheus never returned the series"
            with urllib.request.urlopen(query, timeout=10) as response:
                result = json.load(response)["data"]["result"]
            if not result:
                time.sleep(0.5)
        assert result[0]["metric"]["name"] == "ahu" and result[0]["metric"]["job"] == "tcrl"
        assert float(result[0]["value"][1]) == steps
    finally:
        if prometheus is not None:
            prometheus.terminate()
            prometheus.wait(timeout=20)
        stop_server(server)
