"""Every error code of proto/PROTOCOL.md raises its own tcrl.TcrlError subclass, live where
the server can be made to send it; a missing server raises tcrl.Timeout instead of hanging."""
import os
import re
import threading

import numpy as np
import pytest
import zmq

import tcrl
from tcrl.errors import ERRORS_BY_CODE, error_from_reply

PROTOCOL = os.path.join(os.path.dirname(__file__), "..", "..", "..", "proto", "PROTOCOL.md")


def documented_codes():
    text = open(PROTOCOL, encoding="utf-8").read()
    table = text.split("## Error codes", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `(\w+)` \|", table, re.M)


def test_every_documented_code_has_its_exception_class():
    codes = documented_codes()
    assert len(codes) == 9
    for code in codes:
        error = error_from_reply({"ok": False, "error": {"code": code, "message": "why"}})
        assert type(error) is ERRORS_BY_CODE[code] and isinstance(error, tcrl.TcrlError)
        assert (error.code, error.message, str(error)) == (code, "why", f"{code}: why")
    assert set(ERRORS_BY_CODE) == set(codes)


def test_a_code_this_package_does_not_know_keeps_its_code():
    error = error_from_reply({"ok": False, "error": {"code": "quota", "message": "later"}})
    assert type(error) is tcrl.TcrlError and error.code == "quota"
    assert error_from_reply({"ok": False}).code == "internal"


@pytest.fixture
def client(start_server):
    with tcrl.Client(start_server("--learner", "sync", "--max-sessions", "1"), timeout=5) as c:
        yield c


def test_the_server_errors_raise_their_classes_and_the_server_keeps_serving(client):
    connection = client.connection
    with pytest.raises(tcrl.BadMessage):
        raise error_from_reply(connection.exchange(b"\xc1"))
    with pytest.raises(tcrl.BadVersion):
        raise error_from_reply(connection.call({"v": 2, "op": "hello"}))
    with pytest.raises(tcrl.UnknownOp, match="fly"):
        client.request("fly")
    with pytest.raises(tcrl.UnknownSession):
        client.request("stats", session="0000000000000000")
    with pytest.raises(tcrl.BadField, match="algo"):
        client.create_session(algo="ppo", obs_dim=4, action={"n": 2})
    session = client.create_session(algo="dqn", obs_dim=4, action={"n": 2})
    with pytest.raises(tcrl.BadField, match="expected 4"):
        session.act(np.zeros(3))
    with pytest.raises(tcrl.BadField):
        session.step(np.array([0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(tcrl.LimitExceeded, match="sessions"):
        client.create_session(algo="dqn", obs_dim=4, action={"n": 2})
    with pytest.raises(tcrl.Unavailable, match="state-dir"):
        session.save()
    assert client.hello()["server"] == "tcrl"
    assert session.stats()["env_steps"] == 0


def test_no_server_raises_timeout_after_the_retries():
    with zmq.Context().socket(zmq.ROUTER) as silent:  # accepts connections, never answers
        port = silent.bind_to_random_port("tcp://127.0.0.1")
        with tcrl.Client(f"tcp://127.0.0.1:{port}", timeout=0.05, retries=2) as client:
            with pytest.raises(tcrl.Timeout, match="3 attempts") as raised:
                client.hello()
            assert isinstance(raised.value, TimeoutError) and raised.value.code == "timeout"
            assert client.connection.retries_used == 2


def test_a_malformed_endpoint_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="tcp://host:port"):
        tcrl.Client("localhost:5555")
    with pytest.raises(ValueError, match="cannot connect to 'tcp://127.0.0.1'"):
        tcrl.Client("tcp://127.0.0.1")


def fake_server(answer):
    """A ROUTER on a free port whose thread calls answer(n, request_frames) for each
    request n = 0, 1, ... and sends back the list of bodies it returns."""
    context = zmq.Context.instance()
    router = context.socket(zmq.ROUTER)
    port = router.bind_to_random_port("tcp://127.0.0.1")
    stop = threading.Event()

    def serve():
        n = 0
        while not stop.is_set():
            if router.poll(20):
                identity, empty, body = router.recv_multipart()
                for reply in answer(n, body):
                    router.send_multipart([identity, b"", reply])
                n += 1
        router.close(linger=0)

    thread = threading.Thread(target=serve)
    thread.start()
    return f"tcp://127.0.0.1:{port}", lambda: (stop.set(), thread.join())


def test_a_lost_reply_is_retried_and_a_stale_reply_discarded():
    def answer(n, body):
        request = tcrl.wire.unpack(body)
        if n == 0:
            return []  # the first attempt's reply is lost
        stale = tcrl.wire.pack({"v": 1, "id": request["id"] - 1, "ok": True, "server": "stale"})
        return [stale, tcrl.wire.pack({"v": 1, "id": request["id"], "ok": True, "server": "fake"})]

    endpoint, stop = fake_server(answer)
    try:
        with tcrl.Client(endpoint, timeout=1.0, retries=1) as client:
            assert client.hello()["server"] == "fake"
            assert client.connection.retries_used == 1
    finally:
        stop()


def test_a_peer_that_is_not_tcrl_raises_bad_reply():
    endpoint, stop = fake_server(lambda n, body: [b"HTTP/1.1 400"])
    try:
        with tcrl.Client(endpoint, timeout=1, retries=0) as client:
            with pytest.raises(tcrl.BadReply):
                client.hello()
    finally:
        stop()


def test_a_reply_missing_its_field_raises_bad_reply():
    def answer(n, body):
        request = tcrl.wire.unpack(body)
        return [tcrl.wire.pack({"v": 1, "id": request["id"], "ok": True, "session": True})]

    endpoint, stop = fake_server(answer)
    try:
        with tcrl.Client(endpoint, timeout=1, retries=0) as client:
            with pytest.raises(tcrl.BadReply, match="'session'"):
                client.create_session(algo="dqn", obs_dim=4, action={"n": 2})
            with pytest.raises(tcrl.BadReply, match="'sessions'"):
                client.list()
            with pytest.raises(tcrl.BadReply, match="'stats'"):
                tcrl.Session(client, "0000000000000000").stats()
    finally:
        stop()


def test_a_session_still_being_restored_is_asked_again_after_the_hint():
    def answer(n, body):
        request = tcrl.wire.unpack(body)
        if request["op"] == "stats" and n < 2:  # restoring: retry after 20 ms
            return [tcrl.wire.pack({"v": 1, "id": request["id"], "ok": False,
                                    "error": {"code": "unavailable", "message": "restoring", "retry_after_ms": 20}})]
        if request["op"] == "save":  # unavailable without a hint: no retry
            return [tcrl.wire.pack({"v": 1, "id": request["id"], "ok": False,
                                    "error": {"code": "unavailable", "message": "disk full"}})]
        return [tcrl.wire.pack({"v": 1, "id": request["id"], "ok": True, "stats": {"env_steps": 7}})]

    endpoint, stop = fake_server(answer)
    try:
        with tcrl.Client(endpoint, timeout=1, retries=0) as client:
            session = tcrl.Session(client, "0000000000000000")
            assert session.stats()["env_steps"] == 7  # after two answers to wait
            with pytest.raises(tcrl.Unavailable, match="disk full"):
                session.save()
    finally:
        stop()
