"""tcrl.Client: the server-wide operations (hello, create, list) over one connection."""
import os
import secrets
import time

from . import wire
from .connection import Connection
from .errors import Unavailable, UnknownSession, error_from_reply
from .keys import load_curve_keys
from .session import Session

_ENVELOPE = ("v", "id", "ok")

DEFAULT_TIMEOUT = 3.0  # seconds one attempt waits for a reply
DEFAULT_RETRIES = 3    # resends, on a fresh socket, before tcrl.Timeout
MAX_UNAVAILABLE_WAIT = 60.0  # seconds a request is asked again while the server answers unavailable with a hint


class Client:
    """A connection to one tcrl-server at ``endpoint`` (default: $TCRL_ENDPOINT, else
    tcp://127.0.0.1:5555, the server's default).

    ``timeout`` is how long one attempt waits for a reply, in seconds; ``retries`` is how
    many times a request is sent again (on a fresh socket) before tcrl.Timeout is raised.
    Every error reply raises a subclass of tcrl.TcrlError, except that a request answered
    ``unavailable`` with a retry hint (a session a restarted server is still restoring) is
    asked again after the hint, for up to a minute. A Client is not thread-safe:
    use one per thread. As a context manager it closes its socket at the end of the block.

    For a CURVE server (``tcrl-server --curve-secret-key``), ``server_key`` is the path of
    the server's public certificate (its NAME.key) and ``client_key`` the path of this
    client's secret one (NAME.key_secret); they default to $TCRL_SERVER_KEY and
    $TCRL_CLIENT_KEY. A server that refuses the handshake raises tcrl.Refused.

        with tcrl.Client("tcp://127.0.0.1:5555") as client:
            print(client.hello()["version"])
    """

    def __init__(self, endpoint=None, timeout=DEFAULT_TIMEOUT, retries=DEFAULT_RETRIES, server_key=None,
                 client_key=None):
        if endpoint is None:
            endpoint = os.environ.get("TCRL_ENDPOINT", "tcp://127.0.0.1:5555")
        if server_key is None and client_key is None:
            server_key = os.environ.get("TCRL_SERVER_KEY") or None
            client_key = os.environ.get("TCRL_CLIENT_KEY") or None
        curve = load_curve_keys(server_key, client_key)
        self.connection = Connection(endpoint, timeout=timeout, retries=retries, curve=curve)
        self._limits = None

    @property
    def endpoint(self):
        """The server's ZeroMQ endpoint."""
        return self.connection.endpoint

    def request(self, op, **fields):
        """Sends one request of operation ``op`` and returns the reply without its envelope
        (``v``, ``id``, ``ok``). Raises the TcrlError subclass of an error reply. The
        methods below are built on this; it is public for operations a newer server adds."""
        give_up = time.monotonic() + MAX_UNAVAILABLE_WAIT
        while True:
            reply = self.connection.call({"op": op, **fields})
            if reply.get("ok") is True:
                return {k: v for k, v in reply.items() if k not in _ENVELOPE}
            error = error_from_reply(reply)
            # Not applied, and the server says when to ask again (a session still being restored).
            if isinstance(error, Unavailable) and error.retry_after_ms is not None and time.monotonic() < give_up:
                time.sleep(min(max(error.retry_after_ms, 1), 5000) / 1000.0)
                continue
            raise error

    def hello(self):
        """The server's identity and limits: ``server``, ``version``, ``protocol``,
        ``algos``, ``ops``, ``learner``, ``limits`` (max_message_bytes, max_batch, ...),
        ``curve`` (whether connections are authenticated) and, with CURVE, ``client``: this
        client's ``key``, its certificate ``name`` and whether it is ``admin``."""
        reply = self.request("hello")
        self._limits = reply.get("limits", {})
        return reply

    @property
    def limits(self):
        """The server's limits from ``hello`` (asked once, then cached)."""
        if self._limits is None:
            self.hello()
        return self._limits

    def create_session(self, algo, obs_dim, action, config=None, seed=None, name=None, preset=None, guards=None):
        """Creates a learning session and returns its Session.

        ``algo`` is ``tc-dqn``, ``dqn``, ``tc-ddpg`` or ``ddpg``; ``obs_dim`` the observation
        length; ``action`` is ``{"n": N}`` for N discrete actions (DQN) or
        ``{"low": [...], "high": [...]}`` for a box (DDPG). ``config`` maps agent settings
        to values (the keys of ``tcrl-train --algo A --show-config``); ``seed`` seeds the
        agent (default 0); ``name`` labels it in ``list``; ``preset`` names settings to start
        from, beneath ``config``: ``tcrl`` (the defaults), ``paper`` or ``building-15min``
        (15-minute control steps: gamma 0.95 for a discrete choice, 0.99 and twin critics for
        continuous settings, running input scaling). ``guards`` are guard rails for a live
        plant (proto/PROTOCOL.md, "Guard rails and the fallback"): ``action_low``,
        ``action_high``, ``max_change``, ``discrete_low``, ``discrete_high``,
        ``min_steps_between_changes``, ``safe_ranges`` (a list of ``{"obs": i, "low": a,
        "high": b}``) and ``fallback_hold_steps``. Raises tcrl.BadField for an
        invalid field or setting (the message names it) and tcrl.LimitExceeded when the
        server is full. A ``create`` retried after a timeout answers the session the first
        made (its token says it is the same).
        """
        # A create sent again (its reply was late) answers the session its first made.
        request = {"algo": algo, "obs_dim": obs_dim, "action": action, "token": secrets.token_hex(8)}
        if config is not None:
            request["config"] = dict(config)
        if seed is not None:
            request["seed"] = seed
        if name is not None:
            request["name"] = name
        if preset is not None:
            request["preset"] = preset
        if guards is not None:
            request["guards"] = dict(guards)
        session_id = wire.reply_field(self.request("create", **request), "create", "session", str)
        return Session(self, session_id, algo=algo, obs_dim=obs_dim, name=name, owned=True)

    def session(self, session_id):
        """Attaches to an existing session (created by any client, or restored from a
        checkpoint). Raises tcrl.UnknownSession when the server has none with that id."""
        for entry in self.list():
            if entry.get("session") == session_id:
                return Session(self, session_id, algo=entry.get("algo"), obs_dim=entry.get("obs_dim"),
                               name=entry.get("name"), owned=False)
        raise UnknownSession(f"no session {session_id!r} on {self.endpoint}")

    def list(self):
        """Every session this client may reach (with CURVE: its own, or all for an admin): a
        list of maps with ``session``, ``algo``, ``name``, ``obs_dim``, ``env_steps`` and
        ``episodes``, and with CURVE the ``owner``'s certificate name."""
        return wire.reply_field(self.request("list"), "list", "sessions", list)

    def close(self):
        """Closes the connection. Sessions stay on the server."""
        self.connection.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"tcrl.Client({self.endpoint!r})"
