#!/usr/bin/python3
"""A light client's act latency while other connections flood the server, for several
tcrl-server builds in alternating runs.

    bench/fairness.py [--repeats 2] [--requests 1000] before=/tmp/before/tcrl-server now=build/bin/tcrl-server

Each run starts a fresh server (plaintext, loopback, async learner) and, for --seconds:
- 20 flooding connections that never read their replies, each sending a burst of 20
  `stats` requests every 20 ms;
- one heavy client sending an `act` of about 786 KB (1 365 observations of 64 values)
  every 50 ms, reading its replies;
- the light client, timing `act` on one 4-value observation every 5 ms.
The flood and the heavy client run in processes of their own, so the light client's
timings share no interpreter lock with them.
Prints the light client's act p50, p99 and max per run, and the medians per build. The
same light client with no flood is measured first, as the reference, and then the heavy
act alone (20 of them, one at a time), and a light act sent 0.2 ms after a heavy one from
another connection (100 of them): how long a heavy request holds the others up.
"""
import argparse
import multiprocessing
import statistics
import subprocess
import time

import msgpack
import numpy as np
import zmq


def request(body):
    return [b"", msgpack.packb({"v": 1, **body}, use_bin_type=True)]


def call(socket, body):
    socket.send_multipart(request(body))
    return msgpack.unpackb(socket.recv_multipart()[-1], raw=False)


def create(socket, obs_dim):
    reply = call(socket, {"op": "create", "algo": "dqn", "obs_dim": obs_dim, "action": {"n": 4}})
    assert reply["ok"], reply
    return reply["session"]


def flood(context, endpoint, session, stop):
    sockets = []
    for _ in range(20):
        s = context.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.connect(endpoint)
        sockets.append(s)
    burst = request({"op": "stats", "session": session})
    while not stop.is_set():
        for s in sockets:
            for _ in range(20):
                try:
                    s.send_multipart(burst, flags=zmq.NOBLOCK)
                except zmq.Again:
                    break
        time.sleep(0.02)
    for s in sockets:
        s.close()


def heavy_body(session):
    obs = np.random.default_rng(0).uniform(-1, 1, (1365, 64)).tolist()
    return request({"op": "act", "session": session, "obs": obs})


def heavy_alone(context, endpoint, session, n=20):
    """The median time of one heavy act with nothing else going on, in ms."""
    s = context.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(endpoint)
    body = heavy_body(session)
    times = []
    for _ in range(n):
        start = time.perf_counter()
        s.send_multipart(body)
        s.recv_multipart()
        times.append((time.perf_counter() - start) * 1e3)
    s.close()
    return statistics.median(times)


def light_behind_heavy(context, endpoint, light_session, heavy_session, n=100):
    """The median time of a light act sent 0.2 ms after a heavy act, from another connection,
    in ms: how long the heavy request holds the network thread."""
    heavy_socket, light_socket = context.socket(zmq.DEALER), context.socket(zmq.DEALER)
    for s in (heavy_socket, light_socket):
        s.setsockopt(zmq.LINGER, 0)
        s.connect(endpoint)
    heavy_request = heavy_body(heavy_session)
    light_request = request({"op": "act", "session": light_session, "obs": [0.1, -0.2, 0.3, 0.0], "explore": False})
    times = []
    for _ in range(n):
        heavy_socket.send_multipart(heavy_request)
        time.sleep(0.0002)
        start = time.perf_counter()
        light_socket.send_multipart(light_request)
        light_socket.recv_multipart()
        times.append((time.perf_counter() - start) * 1e3)
        heavy_socket.recv_multipart()
    heavy_socket.close()
    light_socket.close()
    return statistics.median(times)


def heavy(context, endpoint, session, stop):
    s = context.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.setsockopt(zmq.RCVTIMEO, 5000)
    s.connect(endpoint)
    body = heavy_body(session)
    while not stop.is_set():
        s.send_multipart(body)
        try:
            s.recv_multipart()
        except zmq.Again:
            pass
        time.sleep(0.05)
    s.close()


def light(context, endpoint, session, n):
    s = context.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.setsockopt(zmq.RCVTIMEO, 5000)
    s.connect(endpoint)
    body = request({"op": "act", "session": session, "obs": [0.1, -0.2, 0.3, 0.0], "explore": False})
    times = []
    for _ in range(n):
        start = time.perf_counter()
        s.send_multipart(body)
        reply = msgpack.unpackb(s.recv_multipart()[-1], raw=False)
        times.append((time.perf_counter() - start) * 1e3)
        assert reply["ok"], reply
        time.sleep(0.005)
    s.close()
    return times


def in_process(load, endpoint, session, stop):
    """Runs one load (flood or heavy) with a context of its own, in its own process."""
    context = zmq.Context()
    load(context, endpoint, session, stop)
    context.destroy(linger=0)


def run_once(server, args, flooded):
    process = subprocess.Popen([server, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "error"],
                               stdout=subprocess.PIPE, text=True)
    context = zmq.Context()
    try:
        endpoint = process.stdout.readline().split()[-1]
        setup = context.socket(zmq.DEALER)
        setup.connect(endpoint)
        light_session = create(setup, 4)
        heavy_session = create(setup, 64)
        setup.close()
        stop = multiprocessing.Event()
        loads = []
        if flooded:  # each in a process of its own: a thread would share the light client's GIL
            loads = [multiprocessing.Process(target=in_process, args=(flood, endpoint, heavy_session, stop)),
                     multiprocessing.Process(target=in_process, args=(heavy, endpoint, heavy_session, stop))]
            for p in loads:
                p.start()
            time.sleep(0.5)  # the flood under way
        times = light(context, endpoint, light_session, args.requests)
        stop.set()
        for p in loads:
            p.join()
        times.sort()
        result = {"p50": statistics.median(times), "p99": times[int(0.99 * (len(times) - 1))], "max": times[-1]}
        if not flooded:
            result["heavy_ms"] = heavy_alone(context, endpoint, heavy_session)
            result["behind_ms"] = light_behind_heavy(context, endpoint, light_session, heavy_session)
        return result
    finally:
        context.destroy(linger=0)
        process.terminate()
        process.wait(timeout=60)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("servers", nargs="+", metavar="LABEL=PATH")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--requests", type=int, default=1000, help="light act requests per run")
    args = parser.parse_args()
    servers = [tuple(s.split("=", 1)) for s in args.servers]
    results = {(label, flooded): [] for label, _ in servers for flooded in (False, True)}
    for repeat in range(args.repeats):
        for label, path in servers:
            for flooded in (False, True):
                r = run_once(path, args, flooded)
                results[(label, flooded)].append(r)
                heavy_text = (f", heavy act alone {r['heavy_ms']:.2f} ms, light act just behind it {r['behind_ms']:.2f} ms"
                              if "heavy_ms" in r else "")
                print(f"repeat {repeat + 1} {label} {'flood' if flooded else 'idle'}: p50 {r['p50']:.2f} ms, "
                      f"p99 {r['p99']:.2f} ms, max {r['max']:.2f} ms{heavy_text}", flush=True)
    print("\n| server | load | light act p50 ms | p99 ms | max ms | heavy act alone ms | light act just behind it ms |")
    print("|---|---|---|---|---|---|---|")
    for label, _ in servers:
        for flooded in (False, True):
            rs = results[(label, flooded)]
            med = {k: statistics.median(r[k] for r in rs) for k in ("p50", "p99", "max")}
            heavy_text = (f"{statistics.median(r['heavy_ms'] for r in rs):.2f} | "
                          f"{statistics.median(r['behind_ms'] for r in rs):.2f}" if not flooded else " | ")
            print(f"| {label} | {'flood' if flooded else 'none'} | {med['p50']:.2f} | {med['p99']:.2f} | "
                  f"{med['max']:.2f} | {heavy_text} |")


if __name__ == "__main__":
    main()
