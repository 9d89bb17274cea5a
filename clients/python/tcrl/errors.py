"""The exceptions tcrl raises: one class per error code of proto/PROTOCOL.md, and Timeout.

Every class derives from TcrlError, whose ``code`` is the server's error code and whose
``message`` is the server's explanation (``obs has 3 values, expected 4``).
"""


class TcrlError(Exception):
    """An error reply from tcrl-server, or no reply at all (Timeout).

    ``code`` is the protocol's error code (``bad_field``, ``unknown_session``, ...);
    ``message`` says what was expected and what came; ``retry_after_ms`` is the server's
    hint for a refusal that passes by itself (else None).
    """

    code = "error"

    def __init__(self, message, code=None, retry_after_ms=None):
        super().__init__(message)
        self.message = message
        self.retry_after_ms = retry_after_ms
        if code is not None:
            self.code = code

    def __str__(self):
        return f"{self.code}: {self.message}"


class BadMessage(TcrlError):
    """The request was not one msgpack map in the frames ["", body]."""
    code = "bad_message"


class BadVersion(TcrlError):
    """The request's protocol version is not one the server speaks."""
    code = "bad_version"


class UnknownOp(TcrlError):
    """The server has no such operation."""
    code = "unknown_op"


class BadField(TcrlError):
    """A field was missing, of the wrong type or size, not finite, out of range, or an invalid setting."""
    code = "bad_field"


class UnknownSession(TcrlError):
    """No session has that id (never created, closed, or lost with a server that had no state dir)."""
    code = "unknown_session"


class LimitExceeded(TcrlError):
    """A server limit was reached: message size, sessions, actor streams, batch size or memory."""
    code = "limit"


class Unavailable(TcrlError):
    """The operation needs something the server was not started with (save without --state-dir)."""
    code = "unavailable"


class Unauthorized(TcrlError):
    """With CURVE: the session belongs to another client key (only its creator and admins may use it)."""
    code = "unauthorized"


class Refused(TcrlError, ConnectionError):
    """The server refused the connection's handshake: a CURVE server that does not know this
    client's key, a CURVE server reached without keys (or with the wrong server key), or a
    plaintext server reached with keys. Not a server code: retrying cannot mend it."""
    code = "refused"


class InternalError(TcrlError):
    """A fault inside the server; it keeps serving."""
    code = "internal"


class BadReply(TcrlError):
    """The peer's reply is not a tcrl reply (not one msgpack map): is the endpoint a tcrl-server?"""
    code = "bad_reply"


class Timeout(TcrlError, TimeoutError):
    """No reply came after every retry. Not a server code: the server may be down or unreachable."""
    code = "timeout"


class InputWarning(UserWarning):
    """The server said something of a session's inputs: it decided to scale them itself
    (``obs_scaling`` or ``reward_scaling`` auto), or a signal far from order 1 reached a
    session that does not scale it. Raised with ``warnings.warn`` the moment a step or
    observe reply carries it; ``Session.input_warning`` keeps the newest."""


class RestartWarning(UserWarning):
    """The server was restored from a checkpoint older than this stream's steps (killed
    between checkpoints): the session went back, and ``lost`` of the steps this object sent
    on the stream are not in it. Raised with ``warnings.warn`` and logged at warning."""

    def __init__(self, message, lost=0):
        super().__init__(message)
        self.lost = lost


class ActorWarning(UserWarning):
    """A step took its actor stream over from another connection: if that was another
    process, the two share an actor name and should not (give each its own ``actor``)."""


ERRORS_BY_CODE = {cls.code: cls for cls in (BadMessage, BadVersion, UnknownOp, BadField, UnknownSession,
                                            LimitExceeded, Unavailable, Unauthorized, InternalError)}


def error_from_reply(reply):
    """Returns the exception for an ``ok: false`` reply: the class of its code, or TcrlError
    carrying the code when this package does not know it (a newer server)."""
    error = reply.get("error") if isinstance(reply.get("error"), dict) else {}
    code = error.get("code") if isinstance(error.get("code"), str) else "internal"
    message = error.get("message") if isinstance(error.get("message"), str) else "error reply without a message"
    retry = error.get("retry_after_ms") if isinstance(error.get("retry_after_ms"), int) else None
    cls = ERRORS_BY_CODE.get(code)
    if cls is None:
        return TcrlError(message, code=code, retry_after_ms=retry)
    return cls(message, retry_after_ms=retry)
