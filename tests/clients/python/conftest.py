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


@pytest.fixture
def start_server():
    """Starts a tcrl-server with extra flags and returns its endpoint; every server is
    stopped with SIGTERM at the end of the test, and must exit cleanly."""
    servers = []

    def start(*flags):
        server = subprocess.Popen([executable("tcrl-server"), "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                                   *flags], stdout=subprocess.PIPE, text=True)
        servers.append(server)
        line = server.stdout.readline().strip()
        assert line.startswith("tcrl-server listening on tcp://"), f"unexpected first line {line!r}"
        return line.rsplit(" ", 1)[-1]

    yield start
    for server in servers:
        if server.poll() is None:
            server.send_signal(signal.SIGTERM)
        assert server.wait(timeout=20) == 0


@pytest.fixture
def endpoint(start_server):
    """One sync-learner server (exactly repeatable)."""
    return start_server("--learner", "sync")
