"""A request/reply connection to tcrl-server with ZeroMQ's Lazy Pirate pattern.

Each request waits at most ``timeout`` seconds for its reply. On a timeout the DEALER
socket is closed, reopened and the request sent again, up to ``retries`` times, so a
server restart pauses a client instead of breaking it; after the last attempt
``tcrl.Timeout`` is raised. Delivery is therefore at least once: a retried request may
reach the server twice (``Session.step`` numbers its steps so the server answers a repeat
without applying it again). Replies are matched to requests by ``id``; a late reply to an
earlier attempt is discarded.

With ``curve`` (tcrl.keys.CurveKeys) the connection is encrypted and authenticated. A
handshake the server refuses raises ``tcrl.Refused`` at once instead of waiting out every
retry: a ZAP refusal or a mechanism mismatch, or the connection closed in three handshakes
in a row (what a CURVE server does to a plaintext client or a wrong server key).

A Connection is not thread-safe: use one per thread.
"""
import itertools
import logging
import time

import zmq
from zmq.utils.monitor import recv_monitor_message

from . import wire
from .errors import Refused, Timeout

log = logging.getLogger("tcrl")

_HANDSHAKE_EVENTS = (zmq.EVENT_HANDSHAKE_FAILED_AUTH | zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL
                     | zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL | zmq.EVENT_HANDSHAKE_SUCCEEDED)
CLOSED_HANDSHAKES_TO_GIVE_UP = 3
_FAST_POLL_MS = 50
_MISMATCH_ADVICE = ("with a CURVE server give server_key (the server's NAME.key) and client_key (this client's "
                    "NAME.key_secret); with a plaintext server leave them out")


class Connection:
    """One DEALER socket to ``endpoint`` (for example ``tcp://127.0.0.1:5555``)."""

    def __init__(self, endpoint, timeout=3.0, retries=3, context=None, curve=None):
        if not isinstance(endpoint, str) or "://" not in endpoint:
            raise ValueError(f"endpoint must look like tcp://host:port, got {endpoint!r}")
        if not timeout > 0:
            raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
        if not (isinstance(retries, int) and retries >= 0):
            raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
        self.endpoint = endpoint
        self.timeout = float(timeout)
        self.retries = retries
        self.retries_used = 0  # reconnects so far, over all requests
        self._context = context or zmq.Context.instance()
        self.curve = curve
        self._ids = itertools.count(1)
        self._socket = None
        self._monitor = None
        self._closed_handshakes = 0  # in a row, since the last one that succeeded
        self._open()

    def _close_socket(self):
        if self._monitor is not None:
            self._socket.disable_monitor()
            self._monitor.close(linger=0)
            self._monitor = None
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def _open(self):
        self._close_socket()
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        if self.curve is not None:
            self.curve.apply(self._socket)
        self._monitor = self._socket.get_monitor_socket(_HANDSHAKE_EVENTS)
        self._poller = zmq.Poller()
        self._poller.register(self._socket, zmq.POLLIN)
        self._poller.register(self._monitor, zmq.POLLIN)
        try:
            self._socket.connect(self.endpoint)
        except zmq.ZMQError as e:
            self._close_socket()
            raise ValueError(f"cannot connect to {self.endpoint!r}: {e}") from e

    def _check_handshakes(self):
        """Raises Refused when the monitor's events say the server refuses this client."""
        while self._monitor.poll(0, zmq.POLLIN):
            event = recv_monitor_message(self._monitor)
            kind, value = event["event"], event["value"]
            if kind == zmq.EVENT_HANDSHAKE_SUCCEEDED:
                self._closed_handshakes = 0
            elif kind == zmq.EVENT_HANDSHAKE_FAILED_AUTH:
                raise Refused(f"the server at {self.endpoint} refused this client's CURVE key (ZAP status {value}): "
                              "its public certificate (NAME.key) must be in the server's --authorized-keys directory")
            elif kind == zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL:
                raise Refused(f"the server at {self.endpoint} does not speak this client's security mechanism "
                              f"(ZeroMQ protocol error {value:#x}): {_MISMATCH_ADVICE}")
            else:
                self._closed_handshakes += 1
                if self._closed_handshakes >= CLOSED_HANDSHAKES_TO_GIVE_UP:
                    raise Refused(f"the server at {self.endpoint} closed the connection in each of "
                                  f"{self._closed_handshakes} handshakes: server_key may not be this server's key; "
                                  f"{_MISMATCH_ADVICE}")

    def call(self, request):
        """Sends ``request`` (a map; ``v`` and ``id`` are added) and returns the reply map,
        whether ``ok`` is true or false. Raises tcrl.Timeout when no reply came."""
        request_id = next(self._ids)
        body = wire.pack({"v": wire.PROTOCOL_VERSION, "id": request_id, **request})
        return self.exchange(body, request_id)

    def exchange(self, body, request_id=None):
        """Sends one already encoded body and returns the decoded reply whose ``id`` is
        ``request_id`` (or nil: the server could not read the request's id)."""
        if self._socket is None:
            raise ValueError("the connection is closed")
        for attempt in range(self.retries + 1):
            if attempt > 0:
                self.retries_used += 1
                log.warning("no reply from %s in %.3g s; reconnecting (retry %d of %d)",
                            self.endpoint, self.timeout, attempt, self.retries)
                self._open()
            self._socket.send_multipart([b"", body])
            reply = self._await_reply(request_id, time.monotonic() + self.timeout)
            if reply is not None:
                return reply
        self._open()  # a reply arriving later must not sit in the queue
        attempts = self.retries + 1
        raise Timeout(f"no reply from {self.endpoint} after {attempts} attempt{'s' if attempts > 1 else ''} "
                      f"of {self.timeout:g} s")

    def _await_reply(self, request_id, deadline):
        while True:
            left_ms = (deadline - time.monotonic()) * 1000.0
            if left_ms <= 0:
                return None
            # A reply usually comes within milliseconds: the socket alone is polled first, and
            # the handshake monitor with it only after that, which costs a refusal 50 ms.
            if self._socket.poll(min(_FAST_POLL_MS, max(1, int(left_ms))), zmq.POLLIN):
                ready = {self._socket: zmq.POLLIN}
            else:
                left_ms = (deadline - time.monotonic()) * 1000.0
                if left_ms <= 0:
                    return None
                ready = dict(self._poller.poll(max(1, int(left_ms))))
            if self._monitor in ready:
                self._check_handshakes()
            if self._socket not in ready:
                continue
            frames = self._socket.recv_multipart()
            reply = wire.unpack(frames[-1])
            reply_id = reply.get("id")
            if reply_id is None or reply_id == request_id:
                return reply
            log.debug("discarding a late reply to request %r", reply_id)

    def close(self):
        """Closes the socket; later calls raise ValueError."""
        self._close_socket()
