"""Every operation of the tcrl package against a live tcrl-server."""
import gc
import os
import warnings

import numpy as np
import pytest

import tcrl
import tcrl.wire


@pytest.fixture
def client(endpoint):
    with tcrl.Client(endpoint, timeout=5) as c:
        yield c


def dqn(client, **kw):
    return client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=3, **kw)


def test_hello_reports_the_server_and_its_limits(client):
    hello = client.hello()
    assert hello["server"] == "tcrl" and hello["protocol"] == 1
    assert set(hello["algos"]) == {"tc-dqn", "dqn", "tc-ddpg", "ddpg", "tc-hybrid", "hybrid", "mpc"}
    assert {"hello", "create", "act", "step", "observe", "stats", "save", "list", "close"} <= set(hello["ops"])
    assert not {"v", "id", "ok"} & set(hello)
    assert client.limits["max_batch"] == 4096 and client.limits["max_abs_value"] == 1e6


def test_create_list_and_attach(client):
    discrete = dqn(client, name="setpoints", config={"lr": 5e-4, "hidden": [32, 32]})
    box = client.create_session(algo="tc-ddpg", obs_dim=3, action={"low": np.array([-2.0]), "high": [2.0]})
    assert len(discrete.id) == 16 and discrete.id != box.id
    listed = {s["session"]: s for s in client.list()}
    assert listed[discrete.id]["name"] == "setpoints" and listed[discrete.id]["obs_dim"] == 4
    assert listed[box.id]["algo"] == "tc-ddpg" and listed[box.id]["obs_dim"] == 3
    attached = client.session(discrete.id)
    assert (attached.id, attached.algo, attached.obs_dim, attached.name) == (discrete.id, "tc-dqn", 4, "setpoints")


def test_act_takes_one_observation_or_a_batch_as_numpy_or_lists(client):
    session = dqn(client)
    obs = np.array([0.01, -0.5, 0.25, 1.5], dtype=np.float32)
    greedy = session.act(obs, explore=False)
    assert isinstance(greedy, int) and greedy in (0, 1)
    assert session.act(obs.tolist(), explore=False) == greedy
    assert session.act(obs.astype(np.float64), explore=False) == greedy
    batch = np.stack([obs, -obs, obs * 2])
    actions = session.act(batch, explore=False)
    assert actions.dtype == np.int64 and actions.shape == (3,) and actions[0] == greedy
    assert session.act(batch.tolist(), explore=False).tolist() == actions.tolist()
    assert session.act(batch[:1], explore=False).tolist() == [greedy]
    assert set(session.act(np.zeros((64, 4)), explore=True).tolist()) == {0, 1}  # epsilon starts at 1


def test_raw_plant_values_go_out_in_float64_and_a_scaling_session_takes_them(client):
    # 1e7 W and a third: float32 would round the third away; float64 arrays go out exact.
    raw = np.array([1e7 + 1 / 3, 101325.0])
    assert tcrl.wire.float_array(raw) == [1e7 + 1 / 3, 101325.0]
    assert isinstance(tcrl.wire.float_array(raw.astype(np.float32)), bytes)
    plain = client.create_session(algo="tc-ddpg", obs_dim=2, action={"low": [0.0], "high": [1.0]}, seed=2,
                                  config={"obs_scaling": "none"})
    with pytest.raises(tcrl.BadField, match="obs_scaling"):
        plain.step(raw, reset=True)
    scaled = client.create_session(algo="tc-ddpg", obs_dim=2, action={"low": [0.0], "high": [1.0]}, seed=2,
                                   config={"obs_scaling": "running", "reward_scale": 0.01})
    scaled.step(raw, reset=True)
    for k in range(1, 4):
        reply = scaled.step(raw + k, reward=-250.0)
        assert 0.0 <= reply.action[0] <= 1.0
    inputs = scaled.stats()["inputs"]
    assert inputs["obs_scaling"] == "running" and inputs["obs_count"] == 4
    assert inputs["obs_mean"] == pytest.approx([1e7 + 1 / 3 + 1.5, 101326.5], rel=1e-15)
    assert "input_warning" not in scaled.stats()


def test_act_with_ou_noise_keeps_a_process_per_row_until_reset(client):
    # OU without drift: each act moves a row's noise by sigma sqrt(dt) = 0.1 of the half-range 10.
    session = client.create_session(algo="ddpg", obs_dim=1, action={"low": [-10.0], "high": [10.0]}, seed=4,
                                    config={"learning_starts": 0, "noise": "ou", "ou_theta": 0})
    obs = np.zeros((300, 1))
    greedy = session.act(obs, explore=False)
    for _ in range(16):
        noisy = session.act(obs)
    wandered = np.sqrt(np.mean((noisy - greedy) ** 2))
    restarted = np.sqrt(np.mean((session.act(obs, reset=True) - greedy) ** 2))
    assert 0.3 < wandered < 0.5 and 0.07 < restarted < 0.13


def test_act_on_a_box_returns_float32_actions_inside_it(client):
    session = client.create_session(algo="ddpg", obs_dim=3, action={"low": [-2.0, 0.0], "high": [2.0, 1.0]}, seed=2)
    one = session.act(np.zeros(3))
    assert one.dtype == np.float32 and one.shape == (2,)
    batch = session.act(np.random.default_rng(0).normal(size=(5, 3)), explore=True)
    assert batch.shape == (5, 2)
    assert np.all(batch >= [-2.0, 0.0]) and np.all(batch <= [2.0, 1.0])


def test_act_on_a_guarded_session_keeps_its_bounds_and_says_fallback(client):
    guards = {"action_low": [-0.1], "action_high": [0.1],
              "safe_ranges": [{"obs": 0, "low": 0.0, "high": 30.0}]}
    session = client.create_session("tc-ddpg", obs_dim=2, action={"low": [-1.0], "high": [1.0]}, seed=3, guards=guards)
    rows = np.array([[20.0, 0.01 * i] for i in range(100)] + [[35.0, 0.5]])
    actions, fallback = session.act(rows, with_fallback=True)
    assert actions.shape == (101, 1) and np.all(np.abs(actions) <= 0.1 + 1e-6)
    assert fallback.dtype == bool and fallback.tolist() == [False] * 100 + [True]
    action, out = session.act([35.0, 0.5], with_fallback=True)
    assert out is True and abs(action[0]) <= 0.1 + 1e-6
    assert np.any(np.abs(session.act(rows, unguarded=True)) > 0.1 + 1e-6)  # the policy's own, exploring


def test_a_batch_over_max_batch_is_split_into_several_requests(start_server):
    with tcrl.Client(start_server("--learner", "sync", "--max-batch", "8")) as client:
        session = dqn(client)
        batch = np.random.default_rng(1).normal(size=(20, 4)).astype(np.float32)
        actions = session.act(batch, explore=False)
        assert actions.tolist() == [session.act(row, explore=False) for row in batch]
        transitions = [{"obs": row, "action": 1, "reward": 1.0, "next_obs": row} for row in batch]
        assert session.observe(transitions) == 20
        assert session.stats()["env_steps"] == 20


def test_a_batch_over_max_message_bytes_is_split_into_several_requests(start_server):
    with tcrl.Client(start_server("--learner", "sync", "--max-message-bytes", "4096")) as client:
        session = client.create_session(algo="dqn", obs_dim=100, action={"n": 3})
        batch = np.random.default_rng(2).normal(size=(30, 100)).astype(np.float32)  # 12 000 bytes of floats
        assert session.act(batch, explore=False).tolist() == [session.act(row, explore=False) for row in batch]
        assert session.act(batch.tolist(), explore=False).shape == (30,)
        transitions = [{"obs": row, "action": 0, "reward": 0.5, "next_obs": row} for row in batch]
        assert session.observe(transitions) == 30


def test_a_batch_whose_reply_would_pass_max_reply_bytes_is_split_into_several_requests(start_server):
    with tcrl.Client(start_server("--learner", "sync", "--max-reply-bytes", "20000")) as client:
        box = {"low": [-1.0] * 256, "high": [1.0] * 256}  # about 2.3 KB of reply per row
        session = client.create_session(algo="ddpg", obs_dim=2, action=box,
                                        config={"actor_hidden": [8], "critic_hidden": [8]})
        batch = np.random.default_rng(3).normal(size=(40, 2)).astype(np.float32)
        actions = session.act(batch, explore=False)
        assert actions.shape == (40, 256)
        singles = np.stack([session.act(row, explore=False) for row in batch])
        assert np.allclose(actions, singles, atol=1e-5)  # a batch GEMM may round differently


def test_step_streams_an_episode_and_reports_its_return(client):
    session = dqn(client)
    first = session.step(np.zeros(4), reset=True)
    assert first.action in (0, 1) and not first.episode_ended
    middle = session.step([0.01, 0.02, 0.03, 0.04], reward=1.5)
    assert middle.action in (0, 1) and not middle.repeated
    end = session.step(np.full(4, 0.1), reward=2.0, terminated=True)
    assert end.action is None and end.episode_ended
    assert (end.episode_return, end.episode_length) == (3.5, 2)
    stats = session.stats()
    assert (stats["env_steps"], stats["episodes"], stats["returns"], stats["actors"]) == (2, 1, [3.5], 1)


def test_a_planning_session_steps_with_a_forecast_of_its_exogenous_observations(client):
    session = client.create_session(algo="mpc", obs_dim=2, action={"low": [0.0], "high": [1.0]}, seed=2,
                                    config={"exogenous": [1], "horizon": 4, "samples": 16, "elites": 4,
                                            "learning_starts": 2})
    session.step([2.0, 1.0], reset=True, forecast=[[1.0], [3.0], [3.0]])
    for price in (1.0, 3.0, 1.0):
        reply = session.step([1.5, price], reward=-price * 0.5, forecast=np.full((4, 1), price))
        assert 0.0 <= reply.action[0] <= 1.0
    with pytest.raises(tcrl.BadField, match="needs 3"):
        session.step([1.5, 1.0], reward=0.0, forecast=[[1.0]])
    with pytest.raises(ValueError, match="steps_left"):
        session.step([1.5, 1.0], reward=0.0, steps_left=0)
    # Two actions before the episode's end, one row is all the plan reads.
    reply = session.step([1.5, 1.0], reward=0.0, forecast=[[1.0]], steps_left=2)
    assert 0.0 <= reply.action[0] <= 1.0
    session.step([1.5, 1.0], reward=0.0, steps_left=1)
    stats = session.stats()
    assert stats["gradient_steps"] == 5 and len(stats["model_rmse"]) == 3 and stats["act_ms"]["acts"] == 6
    # The incumbent's action, for the planner to weigh: checked as an action of the session's space.
    reply = session.step([1.5, 1.0], reset=True, forecast=[[1.0]] * 3, incumbent_action=[0.25])
    assert 0.0 <= reply.action[0] <= 1.0
    with pytest.raises(tcrl.BadField, match="incumbent_action"):
        session.step([1.5, 1.0], reward=0.0, forecast=[[1.0]] * 3, incumbent_action=[0.25, 0.5])


def test_steps_are_numbered_so_the_server_answers_a_repeat_without_learning_it(client):
    session = dqn(client)
    session.step(np.zeros(4), actor="a")
    session.step(np.ones(4) * 0.1, reward=1.0, actor="a")  # seq 1
    repeat = client.request("step", session=session.id, actor="a", obs=np.ones(4) * 0.1, reward=1.0,
                            seq=1)
    assert repeat["repeated"] is True
    assert session.stats()["env_steps"] == 1


def test_a_new_session_object_starts_an_episode_on_an_existing_stream(client):
    session = dqn(client)
    for i in range(5):
        session.step(np.full(4, 0.01 * i), reward=1.0, actor="plant")
    again = client.session(session.id)  # a restarted script numbers its steps from 0 again
    assert again.step(np.zeros(4), reward=1.0, actor="plant").action in (0, 1)
    assert again.step(np.zeros(4), reward=1.0, terminated=True, actor="plant").episode_length == 1


def test_actor_streams_are_separate_episodes(client):
    session = dqn(client)
    for actor in ("east", "west"):
        session.step(np.zeros(4), actor=actor)
    session.step(np.zeros(4), reward=1.0, terminated=True, actor="east")
    session.step(np.zeros(4), reward=5.0, actor="west")
    assert session.step(np.zeros(4), reward=5.0, truncated=True, actor="west").episode_return == 10.0
    stats = session.stats()
    assert stats["actors"] == 2 and stats["returns"] == [1.0, 10.0]


def test_observe_learns_explicit_transitions(client):
    session = client.create_session(algo="tc-ddpg", obs_dim=3, action={"low": [-2.0], "high": [2.0]},
                                    config={"learning_starts": 4, "batch": 4})
    one = {"obs": np.zeros(3), "action": np.array([0.5]), "reward": -1.0, "next_obs": [0.1, 0.2, 0.3]}
    assert session.observe(one) == 1
    assert session.observe([dict(one, truncated=True)] * 9) == 9
    stats = session.stats()
    assert stats["env_steps"] == 10 and stats["gradient_steps"] > 0
    with pytest.raises(ValueError, match="next_obs"):
        session.observe({"obs": [0, 0, 0], "action": [0.0], "reward": 0.0})


def test_save_writes_a_checkpoint(start_server, tmp_path):
    with tcrl.Client(start_server("--state-dir", str(tmp_path))) as client:
        session = dqn(client)
        session.step(np.zeros(4))
        session.step(np.zeros(4), reward=1.0)
        saved = session.save()
        assert saved["session"] == session.id and saved["env_steps"] == 1
        assert os.path.isfile(saved["path"]) and os.path.dirname(saved["path"]) == str(tmp_path)


def test_close_drops_the_session(client):
    session = dqn(client)
    session.close()
    assert session.id not in [s["session"] for s in client.list()]
    with pytest.raises(tcrl.UnknownSession):
        session.stats()
    with pytest.raises(tcrl.UnknownSession):
        client.session(session.id)


def test_a_session_block_closes_the_session_it_created(client):
    with dqn(client) as session:
        session.act(np.zeros(4))
    assert client.list() == []


def test_a_session_block_that_raises_keeps_the_session(client):
    with pytest.raises(KeyboardInterrupt):
        with dqn(client) as session:
            raise KeyboardInterrupt
    assert [s["session"] for s in client.list()] == [session.id]


def test_a_block_on_an_attached_session_leaves_it_and_ends_the_streams_it_started(client):
    created = dqn(client)
    created.step(np.zeros(4), actor="kept")
    with client.session(created.id) as attached:
        attached.step(np.zeros(4), actor="notebook-cell")
        assert created.stats()["actors"] == 2
    assert [s["session"] for s in client.list()] == [created.id]
    assert created.stats()["actors"] == 1  # only the attached object's stream ended


def test_a_collected_session_object_ends_its_streams(client):
    created = dqn(client)
    for run in range(3):  # a notebook cell run three times
        attached = client.session(created.id)
        attached.step(np.zeros(4), actor=f"cell-{run}")
        del attached
        gc.collect()
    assert created.stats()["actors"] == 0
    created.step(np.zeros(4), actor="a")
    assert created.end_streams() == 1 and created.stats()["actors"] == 0


def test_close_keeps_the_last_state_aside_unless_discarded(start_server, tmp_path):
    with tcrl.Client(start_server("--state-dir", str(tmp_path))) as client:
        kept = dqn(client)
        kept.step(np.zeros(4))
        kept.step(np.zeros(4), reward=1.0)
        assert kept.close()["kept"] == str(tmp_path / "closed" / f"{kept.id}.ckpt")
        assert os.path.isfile(tmp_path / "closed" / f"{kept.id}.ckpt")
        gone = dqn(client)
        gone.save()
        assert "kept" not in gone.close(discard=True)
        assert not os.path.exists(tmp_path / f"{gone.id}.ckpt")
        assert not os.path.exists(tmp_path / "closed" / f"{gone.id}.ckpt")


def test_a_client_block_closes_the_connection(endpoint):
    with tcrl.Client(endpoint) as client:
        client.hello()
    with pytest.raises(ValueError, match="closed"):
        client.hello()


def test_a_hybrid_session_answers_tuples_and_takes_tuples_or_maps(client):
    session = client.create_session(algo="tc-hybrid", obs_dim=2, action={"n": 5, "low": [-1.0, -1.0], "high": [1.0, 1.0]},
                                    seed=1, config={"dqn_learning_starts": 4, "ddpg_learning_starts": 4,
                                                    "dqn_batch": 4, "ddpg_batch": 4})
    reply = session.step(np.array([0.1, 0.2]), reset=True)
    k, valves = reply.action  # Gymnasium's Tuple(Discrete(5), Box(2)) form
    assert isinstance(k, int) and 0 <= k < 5
    assert valves.dtype == np.float32 and valves.shape == (2,) and np.all(np.abs(valves) <= 1)
    one = session.act(np.array([0.1, 0.2]), explore=False)
    assert isinstance(one, tuple) and isinstance(one[0], int)
    batch = session.act(np.zeros((3, 2), dtype=np.float32), explore=False)
    assert len(batch) == 3 and all(isinstance(a, tuple) and a[1].shape == (2,) for a in batch)
    transitions = [{"obs": [0.0, 0.0], "action": (2, np.array([0.5, -0.5])), "reward": 1.0, "next_obs": [0.1, 0.0]},
                   {"obs": [0.1, 0.0], "action": {"discrete": 4, "continuous": [1.0, 0.0]}, "reward": 0.0,
                    "next_obs": [0.2, 0.0], "terminated": True}]
    assert session.observe(transitions) == 2
    with pytest.raises(tcrl.BadField, match="discrete"):
        session.observe([{"obs": [0.0, 0.0], "action": (9, [0.0, 0.0]), "reward": 0.0, "next_obs": [0.0, 0.0]}])


def test_stats_gives_part_of_the_history_on_request(endpoint):
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2})
        for e in range(3):
            session.step(np.zeros(2), reset=True, actor="north")
            session.step(np.ones(2), reward=float(e), terminated=True, actor="north")
        assert session.stats()["returns"] == [0.0, 1.0, 2.0] and "history" not in session.stats()
        last = session.stats(last_episodes=2)
        assert last["returns"] == [1.0, 2.0]
        assert [(h["episode"], h["actor"], h["env_steps"]) for h in last["history"]] == [(1, "north", 2), (2, "north", 3)]
        assert [h["episode"] for h in session.stats(since_episode=2)["history"]] == [2]
        with pytest.raises(ValueError):
            session.stats(last_episodes=1, since_episode=1)
        assert session.stats()["summary"]["mean_return_100"] == 1.0


def test_a_session_starts_from_a_named_preset(endpoint):
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="tc-ddpg", obs_dim=3, action={"low": [0.0], "high": [1.0]},
                                        preset="building-15min", config={"actor_lr": 5e-4})
        config = session.stats()["config"]
        assert config["gamma"] == "0.99" and config["obs_scaling"] == "running" and float(config["actor_lr"]) == 5e-4
        assert config["twin_critic"] == "true"
        with pytest.raises(tcrl.BadField, match="unknown"):
            client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, preset="fastest")


def test_the_moment_a_session_says_something_of_its_inputs_python_warns(endpoint):
    with tcrl.Client(endpoint) as client:
        # No scaling config, signals in watts and rewards in cents: the session scales them
        # itself when its warm-up ends, and the step that ends it brings the warning.
        session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, seed=3,
                                        config={"learning_starts": 8, "batch": 4})
        session.step(np.array([9000.0, 21.0]), reset=True)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            for k in range(1, 8):
                assert session.step(np.array([9000.0 + 100 * k, 21.0]), reward=-300.0 - k).input_warning is None
        with pytest.warns(tcrl.InputWarning, match="obs_scaling auto"):
            reply = session.step(np.array([9900.0, 21.0]), reward=-300.0)
        assert "reward_scaling auto" in reply.input_warning
        assert session.input_warning == reply.input_warning
        assert session.stats()["inputs"]["scaled_as"] == "running"


def test_train_prints_what_the_server_said_of_the_inputs(endpoint):
    import io

    class Watts:
        def reset(self, seed=None):
            self.t = 0
            return np.array([5000.0]), {}

        def step(self, action):
            self.t += 1
            return np.array([5000.0 + 50 * self.t]), -200.0 * action, False, self.t >= 20, {}

    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="dqn", obs_dim=1, action={"n": 2}, seed=4,
                                        config={"learning_starts": 10, "batch": 4})
        out = io.StringIO()
        with pytest.warns(tcrl.InputWarning):
            tcrl.train(session, Watts(), steps=30, stream=out)
        assert "inputs: observation 0 reached" in out.getvalue()


def test_two_processes_on_one_actor_name_are_told_and_nothing_is_spliced(endpoint):
    with tcrl.Client(endpoint, timeout=5) as first, tcrl.Client(endpoint, timeout=5) as second:
        a = dqn(first)
        b = second.session(a.id)  # the same session, from another connection (another process)
        a.step(np.zeros(4), actor="plant")
        a.step(np.ones(4), reward=1.0, actor="plant")
        with pytest.warns(tcrl.ActorWarning, match="was stepped by another connection"):
            b.step(np.full(4, 5.0), actor="plant")  # its first step on the name starts an episode
        with pytest.raises(tcrl.BadField, match="being stepped by another connection"):
            a.step(np.full(4, 2.0), reward=1.0, actor="plant")
        b.step(np.full(4, 6.0), reward=1.0, actor="plant")
        assert a.stats()["env_steps"] == 2  # one transition each, none made of both plants
