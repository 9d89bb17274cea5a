"""tcrl.train and tcrl.evaluate on Gymnasium-style environment objects."""
import io

import numpy as np
import pytest

import tcrl


class Corridor:
    """A deterministic env: obs is (t, 0); reward t at step t; terminated after `length`
    steps. Records every action it was given."""

    def __init__(self, length):
        self.length = length
        self.t = 0
        self.actions = []
        self.seeds = []

    def reset(self, seed=None):
        self.seeds.append(seed)
        self.t = 0
        return np.array([0.0, 0.0]), {}

    def step(self, action):
        self.actions.append(action)
        self.t += 1
        return np.array([self.t / 10, 0.0]), float(self.t), self.t >= self.length, False, {"t": self.t}


class Valve:
    """A continuous env that checks each action is a float32 array inside [-1, 1]."""

    def reset(self, seed=None):
        return [0.5, -0.5, 0.0], {}

    def step(self, action):
        assert isinstance(action, np.ndarray) and action.dtype == np.float32 and action.shape == (1,)
        assert -1.0 <= action[0] <= 1.0
        return [0.5, -0.5, float(action[0])], -abs(float(action[0])), False, True, {}


@pytest.fixture
def client(endpoint):
    with tcrl.Client(endpoint) as c:
        yield c


def test_train_records_every_episode_and_stops_at_the_budget(client):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 3}, seed=5)
    env = Corridor(length=4)
    out = io.StringIO()
    result = tcrl.train(session, env, steps=10, seed=9, stream=out)
    assert (result.steps, result.returns, result.lengths) == (10, [10.0, 10.0], [4, 4])  # the third is cut
    assert env.seeds == [9, None, None] and set(env.actions) <= {0, 1, 2} and len(env.actions) == 10
    stats = session.stats()
    assert stats["returns"] == [10.0, 10.0] and stats["env_steps"] == 10
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("episode 1  return 10.0  mean10 10.0  step 4  steps/s ")
    assert lines[-1].startswith("10 steps, 2 episodes in ") and "last-10 mean 10.0" in lines[-1]


def test_until_stops_the_run_after_an_episode(client):
    session = client.create_session(algo="tc-dqn", obs_dim=2, action={"n": 2})
    result = tcrl.train(session, Corridor(length=3), steps=1000, until=lambda r: r.episodes == 5, progress=False)
    assert result.stopped_early and result.episodes == 5 and result.steps == 15
    assert session.stats()["episodes"] == 5


def test_train_passes_box_actions_to_the_env(client):
    session = client.create_session(algo="tc-ddpg", obs_dim=3, action={"low": [-1.0], "high": [1.0]}, seed=1)
    result = tcrl.train(session, Valve(), steps=6, progress=False)
    assert result.lengths == [1] * 6 and all(r <= 0 for r in result.returns)


def test_two_runs_on_one_session_are_two_actor_streams(client):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2})
    tcrl.train(session, Corridor(length=2), steps=4, actor="a", progress=False)
    tcrl.train(session, Corridor(length=3), steps=3, actor="b", progress=False)
    assert session.stats()["actors"] == 2 and session.stats()["returns"] == [3.0, 3.0, 6.0]


def test_evaluate_runs_greedy_episodes_without_learning(client):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2})
    assert tcrl.evaluate(session, Corridor(length=3), episodes=2) == [6.0, 6.0]
    assert session.stats()["env_steps"] == 0


def test_evaluate_seeds_each_episode_from_a_list_or_the_first_from_an_int(client):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2})
    env = Corridor(length=2)
    tcrl.evaluate(session, env, episodes=3, seed=[11, 12, 13])
    assert env.seeds == [11, 12, 13]
    env.seeds.clear()
    tcrl.evaluate(session, env, episodes=3, seed=7)
    assert env.seeds == [7, None, None]
    with pytest.raises(ValueError, match="2 per-episode seeds for 3 episodes"):
        tcrl.evaluate(session, env, episodes=3, seed=[1, 2])


def test_an_env_without_gymnasiums_signature_is_a_clear_error(client):
    class OldGym(Corridor):
        def reset(self, seed=None):
            return np.zeros(2)

    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2})
    with pytest.raises(TypeError, match=r"\(obs, info\)"):
        tcrl.train(session, OldGym(3), steps=5, progress=False)
    with pytest.raises(ValueError, match="steps"):
        tcrl.train(session, Corridor(3), steps=0)


def test_shadow_drives_the_env_with_the_incumbent_and_the_session_learns_its_actions(client):
    session = client.create_session("tc-dqn", obs_dim=2, action={"n": 3}, seed=5)
    env = Corridor(4)
    incumbent = lambda obs: 2  # noqa: E731: always the third choice
    result = tcrl.train(session, env, steps=12, progress=False, shadow=incumbent)
    assert env.actions == [2] * 12  # the plant only ever received the incumbent's action
    assert result.episodes == 3
    applied = session.stats()["applied_actions"]
    assert applied["steps"] == 12  # every transition was learned with the applied action
    assert 0 <= applied["agreed"] <= 12


class Thermostat:
    """obs[0] is a temperature that the action raises (1) or lowers (0) by 1 each step."""

    def __init__(self):
        self.temperature = 20.0
        self.actions = []

    def reset(self, seed=None):
        self.temperature = 20.0
        return np.array([self.temperature]), {}

    def step(self, action):
        self.actions.append(int(action))
        self.temperature += 1.0 if action == 1 else -1.0
        return np.array([self.temperature]), -abs(self.temperature - 20.0), False, len(self.actions) % 20 == 0, {}


def test_guard_rails_hand_steps_outside_the_safe_range_to_the_fallback(client):
    guards = {"safe_ranges": [{"obs": 0, "low": 17.5, "high": 22.5}], "fallback_hold_steps": 1}
    session = client.create_session("dqn", obs_dim=1, action={"n": 2}, seed=3, guards=guards)
    env = Thermostat()
    seen = []

    def back_to_20(obs):
        seen.append(float(obs[0]))
        return 0 if obs[0] > 20.0 else 1

    tcrl.train(session, env, steps=200, progress=False, fallback=back_to_20)
    assert seen and all(not (17.5 <= t <= 22.5) or t in (18.0, 22.0) for t in seen)  # out, or the one hold step back in
    stats = session.stats()
    assert stats["guards"]["fallback_steps"] == len(seen)
    assert stats["applied_actions"]["steps"] == len(seen)  # each one told the session what was applied
    assert stats["guards"]["config"] == guards
    with pytest.raises(RuntimeError, match="fallback"):
        tcrl.train(client.create_session("dqn", obs_dim=1, action={"n": 2}, seed=3, guards=guards), Thermostat(),
                   steps=500, progress=False)
    changed = session.set_guards(min_steps_between_changes=2)
    assert changed["changes"][0]["name"] == "guards"
    assert session.stats()["guards"]["config"] == {"min_steps_between_changes": 2}


def test_keep_best_validates_in_evaluation_rounds_and_acts_with_the_kept_policy(client):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 3}, seed=5)
    env, validation_env = Corridor(length=4), Corridor(length=3)
    result = tcrl.train(session, env, steps=20, seed=9, progress=False, keep_best=2, validation_episodes=2,
                        validation_env=validation_env)
    # 5 training episodes: rounds after the 2nd and 4th, and one for the final policy
    assert [episodes for episodes, _ in result.validations] == [2, 4, 5]
    assert all(mean == 6.0 for _, mean in result.validations)  # 1 + 2 + 3, whatever the actions
    assert validation_env.seeds == [9 + tcrl.run_loop.VALIDATION_SEED_OFFSET, None] * 3
    stats = session.stats()
    assert stats["env_steps"] == 20 and stats["episodes"] == 5  # the validation steps are not learned
    evaluation = stats["evaluation"]
    assert (evaluation["rounds"], evaluation["episodes"], evaluation["env_steps"]) == (3, 6, 18)
    assert evaluation["acting"] == "best" and evaluation["best"]["mean_return"] == 6.0
    assert result.kept_best == evaluation["best"]
    assert evaluation["best"]["env_steps"] == 8  # ties keep the first round's policy
    best = session.export(best=True)
    assert best.evaluation == {"mean_return": 6.0, "episodes": 2} and best.env_steps == 8
    assert session.rollback("off")["changes"][0]["name"] == "rollback"
    assert session.stats()["evaluation"]["acting"] == "learned"


def test_a_step_reply_reports_its_evaluation_round_and_bad_rounds_are_refused(client):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 3}, seed=5)
    with pytest.raises(ValueError, match="evaluation"):
        session.step([0.0, 0.0], reset=True, evaluation=0)
    with pytest.raises(tcrl.BadField, match="no best policy"):
        session.export(best=True)
    with pytest.raises(tcrl.BadField, match="no best policy"):
        session.rollback("acting")
    session.step([0.0, 0.0], reset=True, evaluation=1)
    reply = session.step([0.1, 0.0], reward=2.5, terminated=True)
    assert reply.evaluation == {"episode": 1, "episodes": 1, "mean_return": 2.5, "kept": True}
    assert session.stats()["env_steps"] == 0


class Storage:
    """A store of 6-step episodes: obs is (charge, price), the action buys u in [0, 1], the
    price (exogenous) follows a known schedule. forecast() gives the prices to the episode's
    end only, and steps_left() the actions left; it counts the calls."""

    prices = [1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0]

    def __init__(self):
        self.t, self.charge, self.calls = 0, 2.0, {"forecast": 0, "steps_left": 0}

    def reset(self, seed=None):
        self.t, self.charge = 0, 2.0
        return [self.charge, self.prices[0]], {}

    def step(self, action):
        u = float(action[0])
        reward = -self.prices[self.t] * u
        self.charge = 0.8 * self.charge + u
        self.t += 1
        return [self.charge, self.prices[self.t]], reward, False, self.t >= 6, {}

    def forecast(self):
        self.calls["forecast"] += 1
        return [[p] for p in self.prices[self.t + 1:6]]

    def steps_left(self):
        self.calls["steps_left"] += 1
        return 6 - self.t


def test_train_sends_a_planning_session_the_envs_forecast_and_the_episodes_end(client):
    session = client.create_session(algo="mpc", obs_dim=2, action={"low": [0.0], "high": [1.0]}, seed=2,
                                    config={"exogenous": [1], "horizon": 4, "samples": 16, "elites": 4,
                                            "learning_starts": 2})
    env = Storage()
    result = tcrl.train(session, env, steps=12, progress=False)
    assert result.returns and len(result.returns) == 2
    # Every acted step asked: 6 a day (the ending step is not acted on). Without steps_left
    # the server would refuse the forecasts short of the horizon near each day's end.
    assert env.calls == {"forecast": 12, "steps_left": 12}
    assert tcrl.validate(session, Storage(), 1) and session.stats()["evaluation"]["rounds"] == 1
    # The incumbent's action goes with every acted step, computed on the observation acted on.
    seen = []

    def thermostat(obs):
        seen.append(list(obs))
        return [0.5]
    acts_before = session.stats()["act_ms"]["acts"]
    tcrl.train(session, Storage(), steps=12, progress=False, incumbent=thermostat)
    assert len(seen) == 12 and session.stats()["act_ms"]["acts"] == acts_before + 12
    # A session that does not plan gets neither.
    dqn = client.create_session(algo="dqn", obs_dim=2, action={"n": 2}, seed=1)
    other = Storage()
    tcrl.train(dqn, _Discrete(other), steps=6, progress=False)
    assert other.calls == {"forecast": 0, "steps_left": 0}


class _Discrete:
    """Storage driven by a choice of 0 or 1 (the forecast methods passed through)."""

    def __init__(self, env):
        self.env = env
        self.forecast, self.steps_left = env.forecast, env.steps_left

    def reset(self, seed=None):
        return self.env.reset(seed)

    def step(self, action):
        return self.env.step([float(action)])
