#!/usr/bin/python3
"""The real tcrl-server against clients that claim routing ids:

- libzmq numbers a ROUTER's connections from a counter that starts at a rand() value and
  aborts the process when that counter reaches an id a client declared. Unseeded, the
  start is one of the first values of glibc's rand() sequence, so a client that claims the
  ids after each of them crashed the server at the next ordinary connection. Here clients
  claim them (plaintext; plaintext with metrics and a state dir; CURVE with an authorized
  key), then ordinary clients connect one after another and must all be served, by a
  server that is still running;
- a claimant (an id of libzmq's own form: a zero byte, then 4 bytes) gets no reply of any
  kind, so it cannot tell a live id from a free one; the metrics count what it sent.

Usage: check_routing_ids.py BIN_DIR
"""
import ctypes
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

import msgpack
import zmq
import zmq.auth

CLAIMS_PER_START = 24  # ids claimed after each candidate start of the counter
ORDINARY_CLIENTS = 40


def unseeded_starts():
    """The counter starts libzmq would draw from an unseeded rand(): generate_random() is
    rand() | rand() << 31, and the server's sockets take the first few pairs."""
    libc = ctypes.CDLL("libc.so.6")
    libc.srand(1)  # what an unseeded rand() runs from
    values = [libc.rand() for _ in range(16)]
    return sorted({(values[i] | (values[i + 1] << 31)) & 0xFFFFFFFF for i in range(len(values) - 1)})


def claimed_ids():
    return [b"\x00" + struct.pack(">I", (start + k) & 0xFFFFFFFF)
            for start in unseeded_starts() for k in range(CLAIMS_PER_START)]


def start_server(bin_dir, *flags):
    server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--log-level", "error",
                               *flags], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    metrics = None
    if "--metrics-endpoint" in flags:
        metrics = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    return server, endpoint, metrics


def socket_for(context, endpoint, routing_id=None, curve=None):
    s = context.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    if routing_id is not None:
        s.setsockopt(zmq.ROUTING_ID, routing_id)
    if curve is not None:
        server_public, client_public, client_secret = curve
        s.curve_serverkey, s.curve_publickey, s.curve_secretkey = server_public, client_public, client_secret
    s.connect(endpoint)
    return s


def hello(s, request_id):
    s.send_multipart([b"", msgpack.packb({"v": 1, "op": "hello", "id": request_id})])


def unanswered(metrics_url):
    text = urllib.request.urlopen(metrics_url, timeout=5).read().decode()
    found = re.search(r'^tcrl_unanswered_requests_total\{reason="reserved_routing_id"\} (\S+)$', text, re.M)
    return float(found.group(1)) if found else 0.0


def claims_crash_nothing(bin_dir, check, setup, flags, curve=None):
    server, endpoint, metrics = start_server(bin_dir, *flags)
    context = zmq.Context()
    claimants = []
    try:
        for i, routing_id in enumerate(claimed_ids()):
            s = socket_for(context, endpoint, routing_id, curve)
            hello(s, i)
            claimants.append(s)
        served = 0
        for i in range(ORDINARY_CLIENTS):
            s = socket_for(context, endpoint, curve=curve)
            hello(s, 10_000 + i)
            if s.poll(5000):
                reply = msgpack.unpackb(s.recv_multipart()[-1])
                served += reply.get("ok") is True and reply.get("id") == 10_000 + i
            s.close()
        check(f"{setup}: after {len(claimants)} claims on libzmq's next routing ids, every ordinary client is served",
              served == ORDINARY_CLIENTS and server.poll() is None,
              f"{served} of {ORDINARY_CLIENTS} served; server exit status {server.poll()}")
        if metrics is not None and server.poll() is None:
            deadline = time.monotonic() + 10
            while unanswered(metrics) < len(claimants) and time.monotonic() < deadline:
                time.sleep(0.05)
            counted = unanswered(metrics)
            replied = sum(1 for s in claimants if s.poll(0))
            check(f"{setup}: the claimants' requests were counted and none got any reply",
                  counted == len(claimants) and replied == 0, f"{counted:.0f} counted, {replied} replied")
    finally:
        for s in claimants:
            s.close()
        context.term()
        if server.poll() is None:
            server.send_signal(signal.SIGTERM)
        _, err = server.communicate(timeout=20)
    check(f"{setup}: the server stopped cleanly", server.returncode == 0, err[-500:])


def main():
    bin_dir = sys.argv[1]
    failed = []

    def check(name, ok, detail=""):
        print(("ok   " if ok else "FAIL ") + name + ("" if ok or not detail else f": {detail}"))
        if not ok:
            failed.append(name)

    claims_crash_nothing(bin_dir, check, "plaintext", [])
    with tempfile.TemporaryDirectory() as state:
        claims_crash_nothing(bin_dir, check, "plaintext with metrics and a state dir",
                             ["--metrics-endpoint", "127.0.0.1:0", "--state-dir", state])
    with tempfile.TemporaryDirectory() as keys:
        for where, name in (("server", "server"), ("authorized", "plant")):
            subprocess.run([f"{bin_dir}/tcrl-keygen", f"{keys}/{where}", name], check=True, capture_output=True)
        server_public, _ = zmq.auth.load_certificate(f"{keys}/server/server.key")
        client_public, client_secret = zmq.auth.load_certificate(f"{keys}/authorized/plant.key_secret")
        claims_crash_nothing(bin_dir, check, "CURVE with an authorized key",
                             ["--curve-secret-key", f"{keys}/server/server.key_secret",
                              "--authorized-keys", f"{keys}/authorized", "--metrics-endpoint", "127.0.0.1:0"],
                             curve=(server_public, client_public, client_secret))
    print(f"{len(failed)} failed" if failed else "all passed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
