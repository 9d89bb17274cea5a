"""The protocol test vectors (proto/vectors/NAME.msgpack beside NAME.json) decode in Python
to the same values as in C++ (tests/proto/test_codec.cpp checks the same pairs), and the
package's encoder writes the same bytes, numpy float32 arrays as bins included."""
import glob
import json
import os

import msgpack
import numpy as np
import pytest

import tcrl
import tcrl.errors
from tcrl import wire

VECTORS = sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "..", "..", "proto", "vectors", "*.msgpack")))


def as_json(value):
    """The vectors' JSON convention: a bin of float32 is {"$bin_f32": [values]}."""
    if isinstance(value, bytes):
        return {"$bin_f32": np.frombuffer(value, dtype="<f4").astype(float).tolist()}
    if isinstance(value, dict):
        return {k: as_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [as_json(v) for v in value]
    return value


def from_json(value):
    """The request a Python user would build: each $bin_f32 becomes a numpy float32 array."""
    if isinstance(value, dict):
        if set(value) == {"$bin_f32"}:
            return np.array(value["$bin_f32"], dtype=np.float32)
        return {k: from_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [from_json(v) for v in value]
    return value


def expected(path):
    with open(path[: -len(".msgpack")] + ".json", encoding="utf-8") as f:
        return json.load(f)


def test_there_are_request_vectors_for_every_op_hello_lists():
    requested = {expected(p)["op"] for p in VECTORS if "op" in expected(p)}
    hello = expected(os.path.join(os.path.dirname(VECTORS[0]), "hello_reply.msgpack"))
    assert requested == set(hello["ops"])
    assert {"hello", "create", "act", "step", "observe", "stats", "save", "list", "close", "end_stream", "export"} <= requested


@pytest.mark.parametrize("path", VECTORS, ids=os.path.basename)
def test_vector_decodes_to_its_json(path):
    body = open(path, "rb").read()
    assert as_json(msgpack.unpackb(body, raw=False)) == expected(path)


@pytest.mark.parametrize("path", VECTORS, ids=os.path.basename)
def test_the_encoder_writes_the_vector_bytes(path):
    assert wire.pack(from_json(expected(path))) == open(path, "rb").read()


def test_replies_decode_through_the_package():
    path = next(p for p in VECTORS if p.endswith("stats_reply.msgpack"))
    assert wire.unpack(open(path, "rb").read()) == expected(path)


def test_error_vectors_become_the_package_exceptions_with_their_retry_hint():
    def error_of(name):
        path = next(p for p in VECTORS if os.path.basename(p) == name + ".msgpack")
        return tcrl.errors.error_from_reply(wire.unpack(open(path, "rb").read()))

    limited = error_of("limit_reply_retry")
    assert isinstance(limited, tcrl.LimitExceeded) and limited.retry_after_ms == 100
    assert isinstance(error_of("bad_version_reply"), tcrl.BadVersion)
    assert error_of("error_reply").retry_after_ms is None
