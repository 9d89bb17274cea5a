"""msgpack bodies for the tcrl protocol (proto/PROTOCOL.md).

Anywhere in a request, a numpy float32 array goes out as a ``bin`` of little-endian float32
(compact), a float64 array as msgpack float64 numbers (exact: a session with obs_scaling
scales raw plant values in double), other numpy arrays as msgpack arrays, numpy scalars as
plain numbers, and lists as msgpack arrays. Replies decode strings to ``str`` and ``bin``
to ``bytes``.
"""
import msgpack
import numpy as np

from .errors import BadReply

PROTOCOL_VERSION = 1


def float_array(values):
    """Returns the wire form of one float array: a numpy float32 (or float16) array becomes
    float32 bytes (a ``bin``), any other numpy array float64 numbers, and anything else (a
    list or tuple of numbers) is sent as it is, a msgpack array."""
    if isinstance(values, np.ndarray):
        if values.dtype in (np.float32, np.float16):
            return np.ascontiguousarray(values, dtype="<f4").tobytes()
        return np.asarray(values, dtype=np.float64).ravel().tolist()
    return values


def float_arrays(rows):
    """The wire form of a batch of float arrays: a 2-D numpy float32 array with more than one
    row is one ``bin`` of all rows (the protocol's compact batch); anything else is an array
    of rows."""
    if isinstance(rows, np.ndarray):
        if rows.ndim != 2:
            raise ValueError(f"a batch must be 2-D (rows of observations), got shape {rows.shape}")
        if rows.shape[0] > 1 and rows.dtype in (np.float32, np.float16):
            return float_array(rows)
        return [float_array(row) for row in rows]
    return [float_array(row) for row in rows]


def _numpy_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return float_array(value) if np.issubdtype(value.dtype, np.floating) else value.tolist()
    raise TypeError(f"cannot send a value of type {type(value).__name__}")


def pack(message):
    """Encodes one request map."""
    return msgpack.packb(message, use_bin_type=True, default=_numpy_default)


def unpack(body):
    """Decodes one reply body; raises tcrl.BadReply when it is not one msgpack map."""
    try:
        value = msgpack.unpackb(body, raw=False)
    except Exception as e:  # msgpack raises several unrelated types for bad input
        raise BadReply(f"reply is not msgpack ({e})") from e
    if not isinstance(value, dict):
        raise BadReply(f"reply is a msgpack {type(value).__name__}, expected a map")
    return value


def reply_field(reply, op, key, types):
    """Returns reply[key] when it has one of ``types`` (never a bool); raises tcrl.BadReply
    otherwise, so a reply that is not what the protocol says fails clearly."""
    value = reply.get(key)
    if isinstance(value, bool) or not isinstance(value, types):
        raise BadReply(f"the {op} reply has no {key!r} of the expected type (got {value!r:.80})")
    return value
