"""A Python client and the C++ tcrl-cartpole feed one session at the same time."""
import json
import subprocess
import time

import tcrl
from cartpole import CartPole
from conftest import executable

CPP_STEPS = 20_000
PY_STEPS = 2_000


def test_python_and_cpp_actor_streams_train_one_session_together(start_server):
    endpoint = start_server()  # the async learner, as deployed
    with tcrl.Client(endpoint, timeout=10) as client:
        session = client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=2, name="mixed")
        cpp = subprocess.Popen([executable("tcrl-cartpole"), "--endpoint", endpoint, "--session", session.id,
                                "--steps", str(CPP_STEPS), "--eval-episodes", "0", "--json", "--quiet"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            # the C++ stream has joined once the session has steps that Python did not send
            deadline = time.monotonic() + 60
            while session.stats()["env_steps"] == 0:
                assert cpp.poll() is None, cpp.stderr.read()
                assert time.monotonic() < deadline, "tcrl-cartpole sent no step in 60 s"
            before = session.stats()["env_steps"]
            result = tcrl.train(session, CartPole(), steps=PY_STEPS, seed=2, actor="python", progress=False)
            during = session.stats()["env_steps"] - before - PY_STEPS
            out, err = cpp.communicate(timeout=120)
        finally:
            if cpp.poll() is None:
                cpp.kill()
        assert cpp.returncode == 0, err
        summary = json.loads(out.strip().splitlines()[-1])["summary"]
        assert summary["session"] == session.id and summary["steps"] == CPP_STEPS
        assert during > 0, "the C++ client sent no step while the Python client ran"
        stats = session.stats()
        assert stats["actors"] == 2
        assert stats["env_steps"] == CPP_STEPS + PY_STEPS
        cpp_episodes = [json.loads(line) for line in out.strip().splitlines()[:-1]]
        assert stats["episodes"] == len(cpp_episodes) + result.episodes
        assert sorted(stats["returns"]) == sorted([e["return"] for e in cpp_episodes] + result.returns)
