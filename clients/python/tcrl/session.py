"""tcrl.Session: one learning agent on the server, and the operations on it."""
import logging
import os
import socket
import time
import warnings
import weakref
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import wire
from .errors import ActorWarning, InputWarning, LimitExceeded, RestartWarning, TcrlError

log = logging.getLogger("tcrl")


def default_actor():
    """An actor stream name unique to this process: ``py-HOST-PID``."""
    return f"py-{socket.gethostname()[:64]}-{os.getpid()}"


@dataclass
class StepReply:
    """What the server answered to one ``step``.

    ``action`` is the next action (an int for DQN, a float32 array for DDPG), or None when
    this step ended the episode; then ``episode_return`` and ``episode_length`` are the
    stream's sum of rewards and its step count. ``repeated`` is true when the server had
    already applied this step (a retry) and answered it again without learning twice.
    ``input_warning`` is what the server said of the inputs on this step, if anything
    (also raised as an InputWarning). ``fallback`` is true when the session's guard rails
    hand this step to the plant's own controller (an observation is outside its safe
    range): apply the incumbent's action and send it as the next step's
    ``applied_action``. ``guarded`` is true when the guard rails changed the action.
    ``evaluation``, on the step that ends an evaluation episode, is a dict: ``episode``
    and ``episodes`` of its round, and when the round ended with it ``mean_return`` and
    ``kept`` (its policy is now the session's kept best).
    """
    action: Any
    episode_return: Optional[float] = None
    episode_length: Optional[int] = None
    repeated: bool = False
    input_warning: Optional[str] = None
    fallback: bool = False
    guarded: bool = False
    evaluation: Optional[dict] = None

    @property
    def episode_ended(self):
        """True when this step ended the episode (terminated or truncated)."""
        return self.episode_return is not None


def _action_from_wire(action):
    """An int (discrete), a float32 array (box), or for a hybrid session the tuple
    (k, float32 array), Gymnasium's form for a Tuple(Discrete, Box) space."""
    if action is None or isinstance(action, int):
        return action
    if isinstance(action, dict):
        return int(action["discrete"]), np.asarray(action["continuous"], dtype=np.float32)
    return np.asarray(action, dtype=np.float32)


def _batch_from_wire(actions):
    if all(isinstance(a, int) for a in actions):
        return np.asarray(actions, dtype=np.int64)
    if actions and isinstance(actions[0], dict):
        return [_action_from_wire(a) for a in actions]  # a list of (k, array) tuples
    return np.asarray(actions, dtype=np.float32)


def action_to_wire(action):
    """The wire form of an action: a hybrid (k, array) tuple or {"discrete", "continuous"}
    map becomes the protocol's map; a numpy array float values; an int stays."""
    if isinstance(action, dict):
        return {"discrete": int(action["discrete"]), "continuous": wire.float_array(action["continuous"])}
    if isinstance(action, tuple) and len(action) == 2 and isinstance(action[1], (list, tuple, np.ndarray)):
        return {"discrete": int(action[0]), "continuous": wire.float_array(action[1])}
    if isinstance(action, np.ndarray):
        return wire.float_array(action)
    if isinstance(action, np.integer):
        return int(action)
    return action


def _is_batch(obs):
    if isinstance(obs, np.ndarray):
        if obs.ndim not in (1, 2):
            raise ValueError(f"obs must be one observation (1-D) or a batch (2-D), got shape {obs.shape}")
        return obs.ndim == 2
    if not isinstance(obs, (list, tuple)) or len(obs) == 0:
        raise ValueError("obs must be a numpy array or a non-empty list of numbers (or of observations)")
    return isinstance(obs[0], (list, tuple, np.ndarray))


def _chunks(items, size):
    for start in range(0, len(items), size):
        yield items[start:start + size]


def _end_streams(client, session_id, actors):
    """Ends each of actors on the session, then forgets them; quietly stops when the
    connection is closed or the session is gone (at garbage collection nothing may raise)."""
    ended = 0
    for actor in sorted(actors):
        try:
            ended += bool(client.request("end_stream", session=session_id, actor=actor).get("ended"))
        except (TcrlError, ValueError) as e:
            log.debug("could not end actor stream %s of session %s: %s", actor, session_id, e)
            break
    actors.clear()
    return ended


def _end_streams_at_collection(client, session_id, actors):
    """_end_streams with one short attempt per request, so collecting a Session (or leaving
    the interpreter) never waits long for a server that is gone."""
    if not actors:
        return
    connection = client.connection
    timeout, retries = connection.timeout, connection.retries
    connection.timeout, connection.retries = min(timeout, 0.5), 0
    try:
        _end_streams(client, session_id, actors)
    except Exception as e:  # at interpreter exit ZeroMQ may already be gone
        log.debug("could not end the actor streams of session %s: %s", session_id, e)
    finally:
        connection.timeout, connection.retries = timeout, retries


class Session:
    """One session on the server: an agent that acts and learns.

    Get one from Client.create_session or Client.session. Used as a context manager, a
    session this object created is closed when the block ends normally: it leaves the
    server, and a server with --state-dir keeps its last state in STATE_DIR/closed/ (move
    the file back into the state dir to bring it back). When the block raises (a
    KeyboardInterrupt during a long run, say), the session stays on the server and its id is
    logged; attach to it again with Client.session(id). A session attached with
    Client.session(id) is never closed by the block; the block ends the actor streams this
    object started instead, as does garbage collection of the object, so a notebook that
    reruns its cells does not pile up streams on the server.
    """

    def __init__(self, client, session_id, algo=None, obs_dim=None, name=None, owned=False):
        self.client = client
        self.id = session_id
        self.algo = algo
        self.obs_dim = obs_dim
        self.name = name
        self._owned = owned
        self._default_actor = default_actor()
        self._next_seq = {}  # actor -> the seq of its next step
        self._started = set()  # actors whose first step from this object arrived
        self._sent = {}  # actor -> the transitions (steps with a reward) the session should hold from it
        self._evaluating = set()  # actors whose current episode is an evaluation one
        self.lost_env_steps = 0  # steps lost in server restarts from older checkpoints (RestartWarning)
        self.input_warning = None  # the newest thing the server said of this session's inputs
        # At garbage collection the streams this object started are ended (best effort).
        self._finalizer = weakref.finalize(self, _end_streams_at_collection, client, session_id, self._started)

    def _request(self, op, **fields):
        reply = self.client.request(op, session=self.id, **fields)
        said = reply.get("input_warning")
        if isinstance(said, str):
            self.input_warning = said
            warnings.warn(InputWarning(f"session {self.id}: {said}"), stacklevel=3)
        return reply

    def act(self, obs, explore=True, reset=False, unguarded=False, with_fallback=False):
        """Actions for one observation or a batch, without learning.

        ``obs`` is one observation (a 1-D numpy array or a list of numbers), or a batch (a
        2-D numpy array, or a list of observations). Returns an int (DQN) or a float32
        array (DDPG) for one observation; for a batch, an int64 array of shape (k,) or a
        float32 array of shape (k, action_dim). ``explore`` false gives the greedy policy.
        With OU noise (DDPG, ``noise="ou"``), row i explores with the session's i-th act
        noise process, which persists from call to call, so k environments stepped in
        lockstep each get correlated noise; ``reset`` restarts the processes first. A batch
        over the server's ``max_batch`` or ``max_message_bytes`` is sent in several
        requests (and so is one whose reply would pass ``max_reply_bytes``), and each
        request's rows are numbered from 0.

        On a session with guard rails the actions are inside its bounds, unless
        ``unguarded`` asks for the policy's own. ``with_fallback`` returns ``(actions,
        fallback)``: fallback is True (a bool array for a batch) where an observation is
        outside a safe range, so the plant's own controller should act.
        """
        if not _is_batch(obs):
            reply = self._request("act", obs=wire.float_array(obs), explore=explore, reset=bool(reset),
                                  unguarded=bool(unguarded))
            action = _action_from_wire(wire.reply_field(reply, "act", "action", (int, list, dict)))
            return (action, reply.get("fallback") is True) if with_fallback else action
        actions, fallback = [], []
        size = self._items_per_request(wire.float_array(obs[0]))
        while len(actions) < len(obs):
            rows = obs[len(actions):len(actions) + size]
            try:
                reply = self._request("act", obs=wire.float_arrays(rows), explore=explore,
                                      reset=bool(reset) and not actions, unguarded=bool(unguarded))
            except LimitExceeded as e:
                # Its reply would pass max_reply_bytes (refused before acting): fewer rows.
                if size == 1 or "max-reply-bytes" not in e.message:
                    raise
                size = max(1, size // 2)
                continue
            got = wire.reply_field(reply, "act", "action", list)
            actions.extend(got)
            fallback.extend(reply.get("fallback") or [False] * len(got))
        batch = _batch_from_wire(actions)
        return (batch, np.array(fallback, dtype=bool)) if with_fallback else batch

    def step(self, obs, reward=None, terminated=False, truncated=False, reset=False, explore=True, actor=None,
             applied_action=None, evaluation=None, forecast=None, steps_left=None, incumbent_action=None):
        """One environment step of an actor stream: learns from the transition it completes
        and returns a StepReply with the next action.

        ``obs`` is the observation after the previous action (or an episode's first, with
        ``reset=True``; no reward needed then). ``terminated`` marks an end inside the MDP,
        ``truncated`` a time limit; either ends the episode, and the reply's action is None.
        ``actor`` names the stream (default: one name per process, see default_actor); the
        first step this object sends on a stream starts an episode. Steps are numbered, so
        a step the connection retried is applied once. ``applied_action`` is the action the
        plant received after the previous step when it was not the reply's (shadow mode: the
        incumbent's; a guard's or an operator's): the transition is learned with it.
        ``evaluation=N`` on an episode's first step makes it an evaluation episode of a round
        of N: greedy with the policy as it was when the round began, learned from by nobody;
        the session keeps the policy of its best round (``stats()["evaluation"]``,
        ``export(best=True)``, ``rollback``). Later steps of the episode need not repeat it.
        ``forecast`` (an ``mpc`` session that declares ``exogenous`` observations): rows of
        those signals' values ahead, row k for k + 1 steps ahead, one value per declared index.
        ``steps_left``: the actions this episode has left, this one included, when the plant
        ends it at a known step (a simulated day's end): an ``mpc`` session plans no further,
        and its forecast then needs only the rows before that end.
        ``incumbent_action`` (an ``mpc`` session): what the plant's own controller would do on
        ``obs``; the planner rolls it out among its candidates (held, and followed by its last
        plan), so its plan is never worse, by its model, than those. It is not applied.
        """
        actor = self._default_actor if actor is None else actor
        seq = self._next_seq.get(actor, 0)
        self._next_seq[actor] = seq + 1
        request = {"actor": actor, "obs": wire.float_array(obs), "seq": seq, "explore": explore,
                   "reset": bool(reset) or actor not in self._started}
        if reward is not None:
            request["reward"] = reward
        if terminated:
            request["terminated"] = True
        if truncated:
            request["truncated"] = True
        if applied_action is not None:
            request["applied_action"] = action_to_wire(applied_action)
        if forecast is not None:
            request["forecast"] = [[float(v) for v in row] for row in forecast]
        if incumbent_action is not None:
            request["incumbent_action"] = action_to_wire(incumbent_action)
        if steps_left is not None:
            if isinstance(steps_left, bool) or not isinstance(steps_left, (int, np.integer)) or steps_left < 1:
                raise ValueError(f"steps_left is the number of actions the episode has left (1 or more), "
                                 f"not {steps_left!r}")
            request["steps_left"] = int(steps_left)
        if request["reset"]:
            if evaluation is not None and (isinstance(evaluation, bool) or not isinstance(evaluation, int)
                                           or evaluation < 1):
                raise ValueError(f"evaluation is the number of episodes in the round (1 or more), not {evaluation!r}")
            if evaluation is not None:
                request["evaluation"] = evaluation
                self._evaluating.add(actor)
            else:
                self._evaluating.discard(actor)
        reply = self._request("step", **request)
        if not request["reset"] and actor not in self._evaluating:  # evaluation steps are not learned
            self._sent[actor] = self._sent.get(actor, 0) + 1
        held = reply.get("stream_env_steps")
        if isinstance(held, int):  # a restored server: this step started the stream anew, and is lost too
            lost = self._sent.get(actor, 0) - held
            self._sent[actor] = held
            if lost > 0:
                self.lost_env_steps += lost
                message = (f"session {self.id} holds {lost} fewer env steps of actor {actor} than were sent: the server "
                           "restored it from an older checkpoint (a server killed between checkpoints), or the stream "
                           "expired (--actor-idle-seconds); it learns on from where it is")
                log.warning(message)
                warnings.warn(RestartWarning(message, lost), stacklevel=2)
        self._started.add(actor)
        if isinstance(reply.get("actor_warning"), str):
            warnings.warn(ActorWarning(f"session {self.id}: {reply['actor_warning']}"), stacklevel=2)
        said = reply.get("input_warning")
        return StepReply(action=_action_from_wire(reply.get("action")), episode_return=reply.get("episode_return"),
                         episode_length=reply.get("episode_length"), repeated=bool(reply.get("repeated", False)),
                         input_warning=said if isinstance(said, str) else None,
                         fallback=reply.get("fallback") is True, guarded=reply.get("guarded") is True,
                         evaluation=reply.get("evaluation") if isinstance(reply.get("evaluation"), dict) else None)

    def observe(self, transitions, source=None):
        """Learns explicit transitions, as if stepped. ``transitions`` is one map or a list
        of maps with ``obs``, ``action``, ``reward``, ``next_obs`` and optionally
        ``terminated`` and ``truncated``. Returns how many were learned. More than fit the
        server's ``max_batch`` and ``max_message_bytes`` go in several requests; a request
        that times out may have been applied, so a retried observe can learn a batch twice,
        unless the transitions are rows of a ``source``: a map with ``name``, ``first`` (the
        first one's row), ``digests`` (after each row, as tcrl.history.row_digests gives
        them), ``import`` (this import run's id) and optionally ``take_over``. The session
        then keeps how many of the source's rows it holds and answers a repeat of its last
        batch without learning it (tcrl.history uses this).
        """
        if isinstance(transitions, dict):
            transitions = [transitions]
        encoded = []
        for t in transitions:
            missing = {"obs", "action", "reward", "next_obs"} - set(t)
            if missing:
                raise ValueError(f"a transition needs obs, action, reward and next_obs; missing {sorted(missing)}")
            action = t["action"]
            encoded.append({"obs": wire.float_array(t["obs"]), "next_obs": wire.float_array(t["next_obs"]),
                            "action": action_to_wire(action),
                            "reward": t["reward"], "terminated": bool(t.get("terminated", False)),
                            "truncated": bool(t.get("truncated", False))})
        observed = 0
        first = 0
        for chunk in _chunks(encoded, self._items_per_request(encoded[0]) if encoded else 1):
            fields = {"transitions": chunk}
            if source is not None:
                fields["source"] = {"name": source["name"], "first": source["first"] + first,
                                    "digest": source["digests"][first + len(chunk) - 1],
                                    "import": source.get("import", ""), "take_over": bool(source.get("take_over"))}
            observed += wire.reply_field(self._request("observe", **fields), "observe", "observed", int)
            first += len(chunk)
        return observed

    def _items_per_request(self, encoded_item):
        """How many items like this one (encoded) fit one request: at most max_batch, and
        with room for the envelope, within max_message_bytes."""
        limits = self.client.limits
        by_size = (int(limits.get("max_message_bytes", 1 << 20)) - 1024) // (len(wire.pack(encoded_item)) + 16)
        return max(1, min(int(limits.get("max_batch", 4096)), by_size))

    def stats(self, last_episodes=None, since_episode=None):
        """Learning statistics: gradient_steps, target_updates, skipped_target_updates,
        nonfinite_steps, last_td_loss, last_tc_loss, td_loss and tc_loss (averaged over about
        100 gradient steps), replay_size, nets_finite, epsilon (DQN) or noise_scale and
        noise_scales (DDPG: the exploration σ in action units, of the box's first dimension
        and of each), env_steps, episodes, returns (the last 10 000 episode returns), summary (last and
        last-100 mean return, smoothed losses, env and gradient steps per second), actors,
        pending_transitions, and how the session was made: algo, name, obs_dim, action,
        seed, config (every setting), created_at and last_active_at (Unix seconds).

        With ``last_episodes=N`` or ``since_episode=K``, ``returns`` holds only those
        episodes and ``history`` lists them: episode number, return, length, env_steps when
        it ended, time and actor. Watching a long run with ``last_episodes`` costs little."""
        fields = {}
        if last_episodes is not None and since_episode is not None:
            raise ValueError("give last_episodes or since_episode, not both")
        if last_episodes is not None:
            fields["last_episodes"] = last_episodes
        if since_episode is not None:
            fields["since_episode"] = since_episode
        return wire.reply_field(self._request("stats", **fields), "stats", "stats", dict)

    def export(self, best=False):
        """The session's greedy policy as a tcrl.Policy, which runs without the server: its
        input scaling as it is now (running statistics frozen), the acting net, the output
        rule. ``.save(path)`` writes the portable file, ``.to_onnx(path)`` an ONNX model.
        With ``best=True``, the kept best policy (of the best evaluation round); raises
        tcrl.BadField when none is kept."""
        from .policy import Policy
        fields = {"policy": "best"} if best else {}
        return Policy(wire.reply_field(self._request("export", **fields), "export", "policy", dict))

    def rollback(self, to="acting"):
        """Rolls the session back to its kept best policy and returns what changed, as
        configure does. ``"acting"``: the session acts with the kept best while learning goes
        on from its current nets; ``"learning"``: the learner's acting nets take the kept
        best's weights (a DDPG critic stays as it is), and acting follows learning;
        ``"off"``: acting follows learning again. Raises tcrl.BadField when no best policy
        is kept."""
        return self._request("configure", rollback=to)

    def set_guards(self, **guards):
        """Replaces the session's guard rails (the fields of Client.create_session's
        ``guards``; none given: no guard rails) and returns what changed, as configure does."""
        return self._request("configure", guards=guards)

    def configure(self, **settings):
        """Changes settings of the live session and returns what changed: ``changes`` (each
        setting's ``name``, ``from`` and ``to``), ``env_steps`` and ``time`` of the change,
        ``learning``, and with --state-dir ``saved`` (the checkpoint holding it).

        Live settings: ``learning`` (False stops gradient steps, transitions are still
        stored; True resumes without a backlog), the learning rates (``lr``; ``actor_lr``,
        ``critic_lr``), ``updates_per_step``, and the exploration schedule: ``eps_start``,
        ``eps_end``, ``eps_decay_steps``, ``eps_schedule``, ``eps_decay`` (DQN) or
        ``noise_sigma``, ``noise_sigma_end``, ``noise_decay_steps`` (DDPG). A hybrid session
        takes them with its heads' prefixes (``dqn_lr``, ``ddpg_noise_sigma``). Changing the
        exploration restarts its schedule now, from the current epsilon or noise unless
        ``eps_start`` or ``noise_sigma`` is given. The rest (net sizes, replay capacity,
        input scaling, the learning rule) is refused with tcrl.BadField saying why.
        Example: ``session.configure(eps_end=0.01, eps_decay_steps=20000)``."""
        if not settings:
            raise ValueError("configure needs at least one setting, e.g. configure(learning=False)")
        return self._request("configure", settings=settings)

    def train_offline(self, gradient_steps, wait=True, progress=None, poll_s=0.5):
        """Offline passes over what the session holds (its replay buffer: a plant's history
        sent with observe or ``tcrl import``): asks for ``gradient_steps`` more gradient steps
        (a hybrid's heads each that many) with no env steps, and returns the reply (what
        changed, ``gradient_steps_owed``). With ``wait``, returns once the learner has run
        them, calling ``progress(done, total)`` as they go. Raises tcrl.BadField while
        learning is off or before the replay buffer holds anything."""
        if isinstance(gradient_steps, bool) or not isinstance(gradient_steps, int) or gradient_steps < 1:
            raise ValueError(f"gradient_steps must be an integer >= 1, got {gradient_steps!r}")
        reply = self._request("train_offline", gradient_steps=gradient_steps)
        owed = reply.get("gradient_steps_owed", 0)
        while wait and owed > 0:
            if progress is not None:
                progress(max(0, gradient_steps - owed), gradient_steps)
            time.sleep(poll_s)
            owed = self.stats(last_episodes=0)["gradient_steps_owed"]
        if wait and progress is not None:
            progress(gradient_steps, gradient_steps)
        return reply

    def save(self):
        """Writes the session's checkpoint and returns ``path`` and ``env_steps``. Raises
        tcrl.Unavailable when the server was started without --state-dir."""
        return self._request("save")

    def close(self, discard=False):
        """Takes the session off the server. With --state-dir, its last state is kept in
        STATE_DIR/closed/ and the reply's ``kept`` names the file; ``discard=True`` deletes
        its checkpoints instead."""
        reply = self._request("close", discard=bool(discard))
        self._started.clear()  # nothing left to end
        return reply

    def end_streams(self):
        """Ends the actor streams this object started, freeing them on the server; a later
        step on one starts a new episode. Returns how many the server still had."""
        return _end_streams(self.client, self.id, self._started)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, traceback):
        if not self._owned:
            self.end_streams()
            return
        if exc_type is None:
            self.close()
        else:
            log.warning("keeping session %s on %s after %s; Client.session(%r) attaches to it",
                        self.id, self.client.endpoint, exc_type.__name__, self.id)

    def __repr__(self):
        return f"tcrl.Session({self.id!r}, algo={self.algo!r}, name={self.name!r})"
