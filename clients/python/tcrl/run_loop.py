"""Run loops that train or evaluate a session on any environment object with Gymnasium's
signature: ``reset(seed=None) -> (obs, info)`` and ``step(action) -> (obs, reward,
terminated, truncated, info)``. Gymnasium itself is not needed."""
import copy
import time
from dataclasses import dataclass, field
from typing import List, Optional

from .progress import ProgressLine


@dataclass
class RunResult:
    """What a run loop did: the return and length of every finished episode (in order),
    the env steps taken, the wall time in seconds, and whether ``until`` stopped it."""
    returns: List[float] = field(default_factory=list)
    lengths: List[int] = field(default_factory=list)
    steps: int = 0
    wall_s: float = 0.0
    stopped_early: bool = False
    validations: List[tuple] = field(default_factory=list)  # (training episodes so far, validation mean)
    kept_best: Optional[dict] = None  # the session's kept best round (stats()["evaluation"]["best"])

    @property
    def episodes(self):
        """How many episodes ended."""
        return len(self.returns)

    def mean_last(self, n):
        """Mean of the last ``n`` returns (fewer when fewer episodes ended); 0.0 with none."""
        last = self.returns[-n:]
        return sum(last) / len(last) if last else 0.0


def _reset(env, seed):
    out = env.reset(seed=seed) if seed is not None else env.reset()
    if not (isinstance(out, tuple) and len(out) == 2):
        raise TypeError("env.reset() must return (obs, info) as Gymnasium's does")
    return out[0]


def _env_step(env, action):
    out = env.step(action)
    if not (isinstance(out, tuple) and len(out) == 5):
        raise TypeError("env.step() must return (obs, reward, terminated, truncated, info) as Gymnasium's does")
    obs, reward, terminated, truncated, _ = out
    return obs, float(reward), bool(terminated), bool(truncated)


# The validation episodes' first seed is the run's seed plus this (the C++ clients' offset).
VALIDATION_SEED_OFFSET = 1_000_003


def _lookahead(session, env):
    """What a planning session's acted steps carry from an env that offers it: a function
    returning the step fields ``forecast`` (``env.forecast()``: rows of the session's
    exogenous signals ahead, as many as its plan reads) and ``steps_left``
    (``env.steps_left()``: the actions the episode has left); None for an env with neither
    method or a session that does not plan."""
    offered = [name for name in ("forecast", "steps_left") if callable(getattr(env, name, None))]
    if not offered:
        return None
    stats = session.stats()
    if stats.get("algo") != "mpc":
        return None
    horizon = int(float(stats["config"]["horizon"]))

    def fields():
        out = {}
        if "forecast" in offered:
            rows = env.forecast()
            if rows is not None and len(rows) > 0:
                out["forecast"] = rows[:horizon]
        if "steps_left" in offered:
            left = env.steps_left()
            if left:
                out["steps_left"] = left
        return out
    return fields


def _ahead(fields, incumbent=None, obs=None):
    """The step fields of an acted step: the lookahead's, and with an incumbent its action on obs."""
    out = fields() if fields is not None else {}
    if incumbent is not None:
        out["incumbent_action"] = incumbent(obs)
    return out


def validate(session, env, episodes, seed=None, actor=None, max_steps=100_000):
    """One evaluation round of ``episodes`` greedy episodes through the session's ``step``
    op (``evaluation=episodes``): the session acts with its policy as it was when the round
    began, learns nothing, and keeps the policy of its best round. ``seed`` seeds the first
    reset. An ``mpc`` session's steps carry the env's ``forecast()`` and ``steps_left()``
    when it has them, as ``train``'s do. Returns the episodes' returns (the env's rewards)."""
    returns = []
    ahead = _lookahead(session, env)
    for i in range(episodes):
        obs = _reset(env, seed if i == 0 else None)
        reply = session.step(obs, reset=True, actor=actor, evaluation=episodes, **_ahead(ahead))
        total = 0.0
        for t in range(max_steps):
            obs, reward, terminated, truncated = _env_step(env, reply.action)
            total += reward
            truncated = truncated or t == max_steps - 1
            acted = {} if terminated or truncated else _ahead(ahead)
            reply = session.step(obs, reward=reward, terminated=terminated, truncated=truncated, actor=actor,
                                 **acted)
            if terminated or truncated:
                break
        returns.append(total)
    return returns


def train(session, env, steps, seed=None, actor=None, explore=True, until=None, progress=True, stream=None,
          shadow=None, fallback=None, save=False, keep_best=None, validation_episodes=5, validation_env=None,
          incumbent=None):
    """Trains ``session`` on ``env`` for ``steps`` env steps through the server's ``step``
    op: every step sends the observation and reward, and the reply's action drives the
    next one. Returns a RunResult with every finished episode's return.

    ``seed`` is passed to the first ``env.reset``. ``actor`` names the stream (default
    one per process). ``until(result)`` is asked after every episode; true stops the run
    (for example ``lambda r: r.mean_last(10) > 490``). ``progress`` prints the progress
    line to ``stream`` (default stderr) and a closing line. A run stopped by its budget
    mid-episode does not count that episode.

    ``shadow(obs) -> action`` is shadow mode: that controller (the plant's incumbent)
    drives ``env``, and each step sends its action as the next step's ``applied_action``,
    so the session learns from what the incumbent did while its own proposals are only
    compared (``session.stats()["applied_actions"]``). Create such a session with behaviour
    cloning (``config={"bc_weight": 100}``; a hybrid's ``dqn_bc_weight`` and
    ``ddpg_bc_weight``), or its greedy policy extrapolates to actions the incumbent never
    took (docs/ALGORITHMS.md). ``fallback(obs) -> action`` is the
    plant's own controller for the session's guard rails: on a step the server answers
    "fallback" it drives ``env`` instead, and the session is told what it applied. A
    fallback reply without ``fallback`` (or ``shadow``) raises RuntimeError. ``save``
    checkpoints the session at the end (the server needs --state-dir).

    ``keep_best=N`` keeps the best policy: every N training episodes, and once at the end,
    an evaluation round of ``validation_episodes`` greedy episodes (the same starts each
    time: ``validate`` on ``validation_env``, by default a copy of ``env``, seeded with
    ``seed + VALIDATION_SEED_OFFSET``) scores the current policy; the session keeps the
    policy of the best round, and at the end acts with it (``session.rollback("acting")``).
    ``result.validations`` lists the rounds, ``result.kept_best`` the kept one.

    An ``mpc`` session plans: each step that asks for an action carries ``env.forecast()``
    (rows of the session's ``exogenous`` signals ahead, row k for k + 1 steps) and
    ``env.steps_left()`` (the actions the episode has left, this one included) when the env
    has those methods, so the plan reads the env's forecast and stops at the episode's end.
    ``incumbent(obs) -> action`` (an ``mpc`` session): the plant's own controller, whose
    action each acted step carries as ``incumbent_action`` for the planner to weigh.
    """
    if not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if keep_best is not None and not (isinstance(keep_best, int) and keep_best >= 1):
        raise ValueError(f"keep_best is every how many training episodes to validate (1 or more), got {keep_best!r}")
    if keep_best is not None and validation_env is None:
        try:
            validation_env = copy.deepcopy(env)
        except Exception as e:
            raise ValueError(f"keep_best needs a validation_env (a second env like env): env cannot be copied ({e})")
    validation_seed = (seed or 0) + VALIDATION_SEED_OFFSET

    def run_validation():
        returns = validate(session, validation_env, validation_episodes, seed=validation_seed, actor=actor)
        result.validations.append((result.episodes, sum(returns) / len(returns)))

    line = ProgressLine(stream, enabled=progress)
    result = RunResult()
    start = time.monotonic()
    ahead = _lookahead(session, env)
    obs = _reset(env, seed)
    reply = session.step(obs, reset=True, explore=explore, actor=actor, **_ahead(ahead, incumbent, obs))
    episode_return, episode_length = 0.0, 0
    while result.steps < steps:
        applied = shadow(obs) if shadow is not None else None
        if applied is None and reply.fallback:
            if fallback is None:
                raise RuntimeError(f"session {session.id} answered fallback (an observation left its safe range) "
                                   "and train() was given no fallback controller")
            applied = fallback(obs)
        obs, reward, terminated, truncated = _env_step(env, reply.action if applied is None else applied)
        result.steps += 1
        episode_return += reward
        episode_length += 1
        acted = {} if terminated or truncated else _ahead(ahead, incumbent, obs)
        reply = session.step(obs, reward=reward, terminated=terminated, truncated=truncated, explore=explore,
                             actor=actor, applied_action=applied, **acted)
        if reply.input_warning:
            line.note(f"inputs: {reply.input_warning}")
        if not (terminated or truncated):
            continue
        result.returns.append(episode_return)
        result.lengths.append(episode_length)
        elapsed = time.monotonic() - start
        result.stopped_early = until is not None and bool(until(result))
        line.episode(result.episodes, episode_return, result.mean_last(10), result.steps,
                     result.steps / max(elapsed, 1e-9), force=result.episodes == 1 or result.stopped_early)
        if keep_best is not None and result.episodes % keep_best == 0:
            run_validation()
        if result.stopped_early:
            break
        episode_return, episode_length = 0.0, 0
        if result.steps < steps:
            obs = _reset(env, None)
            reply = session.step(obs, reset=True, explore=explore, actor=actor, **_ahead(ahead, incumbent, obs))
    if keep_best is not None:
        if not result.validations or result.validations[-1][0] != result.episodes:
            run_validation()  # the final policy too
        result.kept_best = session.stats()["evaluation"]["best"]
        session.rollback("acting")
    result.wall_s = time.monotonic() - start
    if save:
        session.save()
    line.finish(f"{result.steps} steps, {result.episodes} episodes in {result.wall_s:.1f} s, "
                f"last-10 mean {result.mean_last(10):.1f}" + (", stopped by until" if result.stopped_early else "")
                + (f", kept the best policy (validation mean {result.kept_best['mean_return']:.1f})"
                   if result.kept_best else ""))
    return result


def evaluate(session, env, episodes, seed=None, max_steps=100_000):
    """Runs ``episodes`` greedy episodes with ``act(obs, explore=False)``, without learning,
    and returns their returns. ``seed`` is None (the env's own starts), one int (seeds the
    first reset; later episodes continue the env's generator), or a list of one seed per
    episode, so each episode's start can be reproduced on its own. An episode longer than
    ``max_steps`` is cut there."""
    if isinstance(seed, (list, tuple)):
        if len(seed) != episodes:
            raise ValueError(f"seed has {len(seed)} per-episode seeds for {episodes} episodes")
        seeds = list(seed)
    else:
        seeds = [seed] + [None] * (episodes - 1)
    returns = []
    for i in range(episodes):
        obs = _reset(env, seeds[i])
        total = 0.0
        for _ in range(max_steps):
            obs, reward, terminated, truncated = _env_step(env, session.act(obs, explore=False))
            total += reward
            if terminated or truncated:
                break
        returns.append(total)
    return returns
