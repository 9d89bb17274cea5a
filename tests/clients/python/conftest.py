"""Fixtures for the tcrl package's tests: live tcrl-server processes on free loopback ports.

TCRL_BIN_DIR names the folder of the executables (ctest sets it; default build/bin).
"""
import os
import signal
import subprocess
import sys

import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
sys.path.insert(0, os.path.join(REPO, "clients", "python"))
sys.path.insert(0, os.path.join(REPO, "clients", "python", "examples"))
BIN_DIR = os.environ.get("TCRL_BIN_DIR", os.path.join(REPO, "build", "bin"))


def executable(name):
    path = os.path.join(BIN_DIR, name)
    if not os.access(path, os.X_OK):
        pytest.fail(f"{path} is missing: build first (scripts/build.sh) or set TCRL_BIN_DIR")
    return path


def launch_server(*flags, endpoint="tcp://127.0.0.1:*"):
    """Starts a tcrl-server bound to endpoint (default: a free loopback port) and returns
    the process and the endpoint it printed."""
    server = subprocess.Popen([executable("tcrl-server"), "--endpoint", endpoint, "--log-level", "warn", *flags],
                              stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline().strip()
    assert line.startswith("tcrl-server listening on tcp://"), f"unexpected first line {line!r}"
    return server, line.rsplit(" ", 1)[-1]


def stop_server(server):
    """Stops a server with SIGTERM; it must exit cleanly."""
    if server.poll() is None:
        server.send_signal(signal.SIGTERM)
    assert server.wait(timeout=20) == 0


@pytest.fixture
def start_server():
    """Starts a tcrl-server with extra flags and returns its endpoint; every server is
    stopped at the end of the test, and must exit cleanly."""
    servers = []

    def start(*flags):
        server, endpoint = launch_server(*flags)
        servers.append(server)
        return endpoint

    yield start
    for server in servers:
        stop_server(server)


@pytest.fixture
def endpoint(start_server):
    """One sync-learner server (exactly repeatable)."""
    return start_server("--learner", "sync")
