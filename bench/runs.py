"""Learning runs for the bench drivers: one run is a bundled env client (tcrl-cartpole or
tcrl-pendulum) against a tcrl-server of its own, or tcrl-train in one process. A RunPool
runs many in parallel with a progress line on stderr and keeps every finished run as a
JSON file, so a rerun skips what is already done.

Every run's JSON holds its spec, the client's summary line and its episode lines.
"""
import concurrent.futures
import dataclasses
import json
import os
import subprocess
import sys
import threading
import time

BIN_DEFAULT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "bin")


@dataclasses.dataclass(frozen=True)
class RunSpec:
    env: str                     # cartpole | pendulum
    algo: str                    # tc-dqn | dqn | tc-ddpg | ddpg
    seed: int
    steps: int                   # env step budget
    settings: tuple = ()         # ("key=value", ...) given as --set
    preset: str = "tcrl"         # tcrl | paper
    until_solved: bool = False
    via: str = "server"          # server: the env client through tcrl-server; process: tcrl-train
    learner: str = "async"       # the server's learner (via server only)
    step_rewards: bool = False   # keep every step's reward in the episode lines
    eval_episodes: int = 10
    flags: tuple = ()            # more flags of the client or tcrl-train, as ("--keep-best", "10")

    def key(self):
        """A file name that differs for every spec."""
        parts = [self.via, self.learner if self.via == "server" else "", self.env, self.algo, self.preset,
                 f"s{self.seed}", f"n{self.steps}", "u" if self.until_solved else "", "r" if self.step_rewards else "",
                 f"e{self.eval_episodes}"] + [kv.replace("=", "-").replace(",", "_") for kv in self.settings] + \
                [flag.lstrip("-") for flag in self.flags]
        return "_".join(p for p in parts if p)

    def client_args(self):
        args = ["--algo", self.algo, "--seed", str(self.seed), "--steps", str(self.steps), "--json", "--quiet",
                "--preset", self.preset, "--eval-episodes", str(self.eval_episodes)]
        if self.until_solved:
            args.append("--until-solved")
        if self.step_rewards:
            args.append("--step-rewards")
        for kv in self.settings:
            args += ["--set", kv]
        return args + list(self.flags)


class RunFailed(RuntimeError):
    pass


def _parse_lines(spec, stdout):
    lines = [json.loads(line) for line in stdout.splitlines() if line.strip()]
    if not lines or "summary" not in lines[-1]:
        raise RunFailed(f"{spec.key()}: no summary line in the client's output")
    return {"spec": dataclasses.asdict(spec), "summary": lines[-1]["summary"], "episodes": lines[:-1]}


class Server:
    """A tcrl-server on a free loopback port, for the length of a with-block."""

    def __init__(self, bin_dir, learner="async"):
        self.process = subprocess.Popen(
            [os.path.join(bin_dir, "tcrl-server"), "--endpoint", "tcp://127.0.0.1:*", "--learner", learner,
             "--log-level", "warn"],
            stdout=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        if "listening on" not in line:
            self.process.kill()
            raise RunFailed(f"tcrl-server did not start: {line.strip() or 'no output'}")
        self.endpoint = line.split()[-1]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.process.terminate()
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def run_one(spec, bin_dir=BIN_DEFAULT):
    """Runs spec and returns its record; raises RunFailed with the client's error."""
    if spec.via == "process":
        cmd = [os.path.join(bin_dir, "tcrl-train"), "--env", spec.env] + spec.client_args()
        out = subprocess.run(cmd, capture_output=True, text=True)
    elif spec.via == "server":
        with Server(bin_dir, spec.learner) as server:
            cmd = [os.path.join(bin_dir, f"tcrl-{spec.env}"), "--endpoint", server.endpoint] + spec.client_args()
            out = subprocess.run(cmd, capture_output=True, text=True)
    else:
        raise ValueError(f"via must be server or process, not {spec.via!r}")
    if out.returncode != 0:
        raise RunFailed(f"{spec.key()}: {' '.join(cmd)} exited with {out.returncode}: {out.stderr.strip()[-500:]}")
    return _parse_lines(spec, out.stdout)


def _write_atomically(path, record):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(record, f)
    os.replace(tmp, path)


class RunPool:
    """Runs specs up to jobs at a time, keeping each finished run in run_dir/<key>.json."""

    def __init__(self, run_dir, bin_dir=BIN_DEFAULT, jobs=None, progress=True):
        self.run_dir = run_dir
        self.bin_dir = bin_dir
        self.jobs = jobs or os.cpu_count() or 1
        self.progress = progress
        os.makedirs(run_dir, exist_ok=True)

    def path(self, spec):
        return os.path.join(self.run_dir, spec.key() + ".json")

    def load(self, spec):
        with open(self.path(spec)) as f:
            return json.load(f)

    def run(self, specs):
        """Runs every spec not already kept; returns the records of all, in specs' order.
        A failed run stops the pool (the finished ones stay kept) and raises RunFailed."""
        specs = list(dict.fromkeys(specs))
        todo = [s for s in specs if not os.path.exists(self.path(s))]
        kept = len(specs) - len(todo)
        t_start = time.monotonic()
        done = 0
        lock = threading.Lock()

        def one(spec):
            nonlocal done
            t0 = time.monotonic()
            record = run_one(spec, self.bin_dir)
            record["wall_s"] = time.monotonic() - t0
            _write_atomically(self.path(spec), record)
            with lock:
                done += 1
                self._report(done, len(todo), kept, spec, record, time.monotonic() - t_start)

        if todo:
            with concurrent.futures.ThreadPoolExecutor(self.jobs) as pool:
                futures = [pool.submit(one, s) for s in todo]
                for f in concurrent.futures.as_completed(futures):
                    if f.exception() is not None:
                        for other in futures:
                            other.cancel()
                        raise f.exception()
            if self.progress and sys.stderr.isatty():
                sys.stderr.write("\n")
        return [self.load(s) for s in specs]

    def _report(self, done, total, kept, spec, record, elapsed_s):
        if not self.progress:
            return
        s = record["summary"]
        outcome = (f"solved at {s['solved_at_step']}" if s["solved"] else "not solved") if spec.env == "cartpole" \
            else f"last-10 {s['final_mean_return']:.0f}"
        eta = elapsed_s / done * (total - done)
        line = (f"[{done}/{total} run, {kept} kept] {spec.env} {spec.algo} seed {spec.seed}: {outcome} "
                f"({record['wall_s']:.1f} s) | elapsed {elapsed_s:.0f} s, eta {eta:.0f} s")
        # On a terminal one line that updates in place; in a log one line per run.
        sys.stderr.write(f"\r\x1b[K{line}" if sys.stderr.isatty() else line + "\n")
        sys.stderr.flush()


def seeds_of(text):
    """'1-5,9' -> [1, 2, 3, 4, 5, 9]; raises ValueError naming what it cannot read."""
    out = []
    try:
        for part in text.split(","):
            if "-" in part:
                lo, hi = part.split("-")
                if int(lo) > int(hi):
                    raise ValueError
                out.extend(range(int(lo), int(hi) + 1))
            else:
                out.append(int(part))
    except ValueError:
        raise ValueError(f"seeds {text!r}: expected numbers and ranges such as 1-5,9") from None
    if any(seed < 0 for seed in out):
        raise ValueError(f"seeds {text!r}: seeds are non-negative")
    return out
