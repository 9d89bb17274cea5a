"""tcrl.Residual: a session learns a correction to the plant's incumbent controller."""
import numpy as np
import pytest

import tcrl
from cartpole import CartPole


class Tank:
    """A hybrid plant: a pump stage 0-3 and a valve in [-1, 1] fill a tank whose level is
    the observation; each step's reward is minus the distance to a level of 5."""

    def __init__(self):
        self.level, self.t, self.applied = 0.0, 0, []

    def reset(self, seed=None):
        self.level, self.t = 2.0, 0
        return np.array([self.level]), {}

    def step(self, action):
        stage, valve = action
        assert isinstance(stage, int) and 0 <= stage <= 3 and valve.dtype == np.float32 and valve.shape == (1,)
        assert -1.0 <= valve[0] <= 1.0
        self.applied.append((stage, float(valve[0])))
        self.level += 0.5 * stage - 0.4 * (valve[0] + 1.0)
        self.t += 1
        return np.array([self.level]), -abs(self.level - 5.0), False, self.t >= 20, {}


def tank_rule(obs):
    """The incumbent: pump harder the lower the tank, valve half open."""
    return (3 if obs[0] < 4.0 else 1), [0.0]


def test_a_residual_that_does_not_move_runs_the_incumbent_exactly():
    plant = tcrl.Residual(Tank(), tank_rule, obs_dim=1, action={"n": 4, "low": [-1.0], "high": [1.0]})
    assert plant.obs_dim == 1 + 1 + 1 and plant.action == {"n": 3, "low": [-1.0], "high": [1.0]}
    obs, _ = plant.reset()
    alone = Tank()
    alone_obs, _ = alone.reset()
    for _ in range(20):
        stage, valve = tank_rule(obs[:1])
        assert obs.tolist() == [alone_obs[0], stage, valve[0]]  # the incumbent's action is appended
        obs, reward, _, truncated, info = plant.step((1, np.zeros(1, dtype=np.float32)))
        alone_obs, alone_reward, _, _, _ = alone.step((stage, np.asarray(valve, dtype=np.float32)))
        assert reward == alone_reward and info["applied_action"][0] == stage
    assert truncated and plant.env.applied == alone.applied


def test_a_residual_moves_the_incumbent_one_step_and_half_the_range_inside_the_bounds():
    plant = tcrl.Residual(Tank(), tank_rule, obs_dim=1, action={"n": 4, "low": [-1.0], "high": [1.0]})
    stage, valve = plant.plant_action((3, [0.5]), (2, [0.75]))
    assert stage == 3 and valve.tolist() == [1.0]  # no stage above the last, the valve at its bound
    stage, valve = plant.plant_action((3, [0.5]), (0, [-0.25]))
    assert stage == 2 and valve.tolist() == [0.25]
    discrete = tcrl.Residual(CartPole(), lambda obs: 0, obs_dim=4, action={"n": 2})
    assert discrete.action == {"n": 3} and discrete.obs_dim == 5
    assert discrete.plant_action(0, 0) == 0 and discrete.plant_action(0, 2) == 1
    box = tcrl.Residual(Tank(), lambda obs: [0.0], obs_dim=1, action={"low": [0.0, -2.0], "high": [10.0, 2.0]})
    assert box.action == {"low": [-5.0, -2.0], "high": [5.0, 2.0]} and box.obs_dim == 3


def test_declared_ranges_get_the_incumbents_action_ranges_appended():
    plant = tcrl.Residual(Tank(), tank_rule, obs_dim=1, action={"n": 4, "low": [-1.0], "high": [1.0]})
    assert plant.obs_ranges([0.0], [10.0]) == ([0.0, 0.0, -1.0], [10.0, 3.0, 1.0])
    assert len(plant.obs_ranges([0.0], [10.0])[0]) == plant.obs_dim
    with pytest.raises(ValueError, match="the plant's 1 values each, got 2 and 2"):
        plant.obs_ranges([0.0, 0.0], [1.0, 1.0])


def test_wrong_incumbents_and_plants_are_refused_with_the_reason():
    with pytest.raises(TypeError, match="incumbent must be a callable"):
        tcrl.Residual(Tank(), None, obs_dim=1, action={"n": 4})
    with pytest.raises(ValueError, match="action must be"):
        tcrl.Residual(Tank(), tank_rule, obs_dim=1, action={"low": [0.0]})
    with pytest.raises(ValueError, match="each low below its high"):
        tcrl.Residual(Tank(), tank_rule, obs_dim=1, action={"low": [1.0], "high": [0.0]})
    plant = tcrl.Residual(Tank(), lambda obs: (7, [0.0]), obs_dim=1, action={"n": 4, "low": [-1.0], "high": [1.0]})
    with pytest.raises(ValueError, match=r"incumbent\(obs\)'s choice must be an integer in \[0, 3\], got 7"):
        plant.reset()
    plant = tcrl.Residual(Tank(), lambda obs: (1, [float("nan")]), obs_dim=1, action={"n": 4, "low": [-1.0], "high": [1.0]})
    with pytest.raises(ValueError, match="1 finite continuous values"):
        plant.reset()
    plant = tcrl.Residual(Tank(), lambda obs: 2, obs_dim=1, action={"n": 4, "low": [-1.0], "high": [1.0]})
    with pytest.raises(TypeError, match="a \\(choice, values\\) pair for a hybrid plant"):
        plant.reset()


def test_a_residual_session_trains_through_the_server(endpoint):
    def lean(obs):  # push the cart the way the pole leans
        return int(obs[2] + 0.5 * obs[3] > 0)

    plant = tcrl.Residual(CartPole(), lean, obs_dim=4, action={"n": 2})
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="tc-dqn", obs_dim=plant.obs_dim, action=plant.action, seed=3)
        result = tcrl.train(session, plant, steps=600, seed=3, progress=False)
        stats = session.stats()
        assert (stats["obs_dim"], stats["action"]) == (5, {"n": 3})
        assert result.steps == stats["env_steps"] == 600 and result.returns == stats["returns"]
