"""A server restart pauses a Python training run instead of breaking it: the connection
resends on a fresh socket until the restarted server (which restored the session from its
checkpoint) answers, and the run finishes its budget in the restored session."""
import threading
import time

import tcrl
from cartpole import CartPole
from conftest import launch_server, stop_server

STEPS = 4000


def train_in_background(session):
    """tcrl.train on cart-pole in a thread; returns the thread and where its result (or
    error) goes."""
    outcome = {}

    def run():
        try:
            outcome["result"] = tcrl.train(session, CartPole(), steps=STEPS, seed=3, progress=False)
        except Exception as e:  # reported by the assertions
            outcome["error"] = e

    trainer = threading.Thread(target=run)
    trainer.start()
    return trainer, outcome


def test_training_survives_a_server_restart(tmp_path):
    server, endpoint = launch_server("--state-dir", str(tmp_path))
    servers = [server]
    client = tcrl.Client(endpoint, timeout=0.3, retries=200)
    session = client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=3)
    trainer, outcome = train_in_background(session)
    try:
        with tcrl.Client(endpoint, timeout=5) as monitor:
            deadline = time.monotonic() + 60
            while monitor.session(session.id).stats()["env_steps"] < 1000:
                assert trainer.is_alive() and time.monotonic() < deadline, outcome
        stop_server(server)
        # Down until the client has had to resend: a restart quicker than its 0.3 s timeout
        # would be ridden out by ZeroMQ's own reconnect, and test nothing of the retries.
        deadline = time.monotonic() + 30
        while client.connection.retries_used == 0:
            assert trainer.is_alive() and time.monotonic() < deadline, ("no resend while the server was down", outcome)
            time.sleep(0.05)
        servers.append(launch_server("--state-dir", str(tmp_path), endpoint=endpoint)[0])  # same port and state
        trainer.join(timeout=120)
        assert "error" not in outcome, outcome.get("error")
        assert outcome["result"].steps == STEPS
        with tcrl.Client(endpoint, timeout=5) as monitor:
            restored = monitor.session(session.id).stats()
        # Streams are not checkpointed: the step in flight at the restart reaches the new
        # server as the start of a new stream, so its transition is lost unless the old
        # server had applied it before saving.
        assert STEPS - 1 <= restored["env_steps"] <= STEPS
        assert session.lost_env_steps == STEPS - restored["env_steps"]  # and the session object says so
    finally:
        for server in servers:
            stop_server(server)  # the trainer, if still retrying, then times out and ends
        trainer.join(timeout=120)
        client.close()


def test_a_kill_between_checkpoints_is_told_with_the_steps_lost(tmp_path):
    """kill -9 after a save: the restarted server holds the checkpoint's steps, and the
    session object says (RestartWarning, lost_env_steps) how many of its steps are gone."""
    import signal
    server, endpoint = launch_server("--state-dir", str(tmp_path))
    servers = [server]
    client = tcrl.Client(endpoint, timeout=0.3, retries=200)
    session = client.create_session(algo="dqn", obs_dim=4, action={"n": 2}, seed=3)
    trainer, outcome = train_in_background(session)
    try:
        with tcrl.Client(endpoint, timeout=5) as monitor:
            watched = monitor.session(session.id)
            deadline = time.monotonic() + 60
            while watched.stats()["env_steps"] < 1000:
                assert trainer.is_alive() and time.monotonic() < deadline, outcome
            saved = watched.save()["env_steps"]
            while watched.stats()["env_steps"] < saved + 1000:
                assert trainer.is_alive() and time.monotonic() < deadline, outcome
        server.send_signal(signal.SIGKILL)
        server.wait(timeout=10)
        servers.append(launch_server("--state-dir", str(tmp_path), endpoint=endpoint)[0])
        trainer.join(timeout=120)
        assert "error" not in outcome, outcome.get("error")
        with tcrl.Client(endpoint, timeout=5) as monitor:
            restored = monitor.session(session.id).stats()["env_steps"]
        assert session.lost_env_steps >= 1000
        assert restored + session.lost_env_steps == STEPS
    finally:
        for s in servers:
            if s.poll() is None:
                stop_server(s)
        trainer.join(timeout=120)
        client.close()
