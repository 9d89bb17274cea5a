"""The tcrl command (or python3 -m tcrl): look at and manage the sessions of a running
tcrl-server.

    tcrl [--endpoint E] [--server-key S.key --client-key C.key_secret] hello | list [--settings] | save SESSION | close SESSION
    tcrl ... stats SESSION [--history N | --since K | --returns] | export SESSION out.onnx | out.json [--best]
    tcrl ... rollback SESSION acting | learning | off   (to the kept best policy of the evaluation rounds)
    tcrl ... watch [--interval S]   (a live view of every session until Ctrl-C)
    tcrl ... configure SESSION KEY=VALUE ...   (live settings: learning=false, lr=5e-4, ...)
    tcrl ... import SESSION trend.csv --map map.toml [--batch N] [--source NAME] [--take-over]   (a plant's history, tcrl/history.py)
    tcrl ... train-offline SESSION N [--no-wait]   (N gradient steps on what the session holds)

list prints each session without its settings (stats SESSION shows them); --settings adds
them. stats prints the session's statistics and summary without the episode returns; --history
N adds its last N episodes (return, length, env step, time, actor), --since K those from
episode K on, --returns every kept return as before.

configure changes a live session's settings: learning (true or false), the learning rates,
updates_per_step and the exploration schedule (eps_* for DQN, noise_sigma, noise_sigma_end
and noise_decay_steps for DDPG; a hybrid's with dqn_ or ddpg_ in front). Values are read
as JSON where they parse (true, 0.0005, 20000) and as text otherwise (linear, none).

Prints the reply as JSON on stdout. Exits 1 with the error code and message on stderr
when the server refuses, 2 on a usage error.
"""
import argparse
import json
import time
import sys

from . import history
from .client import DEFAULT_RETRIES, DEFAULT_TIMEOUT, Client
from . import watch as watch_view
from .errors import TcrlError


def make_parser():
    """The command line's parser; its defaults are tcrl.Client's."""
    parser = argparse.ArgumentParser(prog="tcrl", description="Look at and manage the sessions of a "
                                     "running tcrl-server; prints each reply as JSON.")
    parser.add_argument("--endpoint", default=None,
                        help="server endpoint (default: $TCRL_ENDPOINT, else tcp://127.0.0.1:5555)")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT,
                        help=f"seconds per attempt (default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--retries", type=int, default=DEFAULT_RETRIES,
                        help=f"resends before giving up (default {DEFAULT_RETRIES})")
    parser.add_argument("--server-key", default=None,
                        help="a CURVE server's public certificate, its NAME.key (default: $TCRL_SERVER_KEY)")
    parser.add_argument("--client-key", default=None,
                        help="with --server-key: this client's NAME.key_secret (default: $TCRL_CLIENT_KEY)")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    commands.add_parser("hello", help="the server's version, algorithms and limits")
    listing = commands.add_parser("list", help="every session: id, algo, name, obs_dim, action, env_steps, episodes")
    listing.add_argument("--settings", action="store_true", help="also each session's every setting")
    stats = commands.add_parser("stats", help="a session's learning statistics and summary")
    stats.add_argument("session", help="session id")
    history = stats.add_mutually_exclusive_group()
    history.add_argument("--history", type=int, metavar="N", help="also its last N episodes")
    history.add_argument("--since", type=int, metavar="K", help="also its episodes from episode K on")
    history.add_argument("--returns", action="store_true", help="also every kept episode return")
    for name, text in (("save", "write a session's checkpoint"), ("close", "drop a session and its learning state")):
        commands.add_parser(name, help=text).add_argument("session", help="session id")
    configure = commands.add_parser("configure", help="change a live session's settings: learning on/off, "
                                    "learning rates, updates_per_step, exploration schedule")
    configure.add_argument("session", help="session id")
    configure.add_argument("settings", nargs="+", metavar="KEY=VALUE",
                           help="e.g. learning=false, lr=5e-4, eps_end=0.01 eps_decay_steps=20000")
    watch = commands.add_parser("watch", help="a live view of every session, redrawn until Ctrl-C: steps/s, "
                                "last-100 mean return with a sparkline, losses, learner lag, actors")
    watch.add_argument("--interval", type=float, default=2.0, help="seconds between refreshes (default 2)")
    export = commands.add_parser("export", help="write a session's greedy policy to run without a server: "
                                 "PATH.onnx as ONNX, any other PATH as the portable tcrl-policy file (JSON)")
    export.add_argument("session", help="session id")
    export.add_argument("path", help="the file to write (.onnx for ONNX)")
    export.add_argument("--best", action="store_true",
                        help="the session's kept best policy (of its best evaluation round) instead of the acting one")
    rollback = commands.add_parser("rollback", help="roll a session back to its kept best policy: acting (it acts "
                                   "with the kept best, learning goes on from the current nets), learning (the "
                                   "learner takes the kept best's nets) or off (act with what is learned)")
    rollback.add_argument("session", help="session id")
    rollback.add_argument("to", choices=["acting", "learning", "off"], help="what rolls back")
    imported = commands.add_parser("import", help="learn a plant's history: a trend log (CSV) and a map (TOML) "
                                   "naming its observation, action and reward columns become transitions "
                                   "(tcrl/history.py); every row is checked before any is sent; resumable")
    imported.add_argument("session", help="session id")
    imported.add_argument("log", help="the trend log, a CSV file with a header row")
    imported.add_argument("--map", required=True, help="the map file (TOML)")
    imported.add_argument("--batch", type=int, default=1000, help="transitions per observe (default 1000)")
    imported.add_argument("--source", help="the name the session keeps the log's rows under (default: the log's file "
                                           "name); a rerun goes on from what the session holds of it")
    imported.add_argument("--take-over", action="store_true",
                          help="go on although another import of the source sent a batch in the last 30 s (one that "
                               "was stopped)")
    offline = commands.add_parser("train-offline", help="offline passes: N gradient steps on what the session holds "
                                  "(its imported history) with no env steps, before it goes live; waits for them "
                                  "with a progress line")
    offline.add_argument("session", help="session id")
    offline.add_argument("gradient_steps", type=int, help="how many gradient steps (a hybrid's heads each)")
    offline.add_argument("--no-wait", action="store_true", help="return once asked, not when done")
    return parser


def import_log(client, args):
    """tcrl import: the log's transitions into the session, with a progress line on stderr."""
    if args.batch < 1:
        raise ValueError("--batch must be at least 1")
    started = time.monotonic()

    def progress(done, total):
        rate = done / max(time.monotonic() - started, 1e-9)
        print(f"\rimported {done}/{total} transitions ({rate:.0f}/s)", end="", file=sys.stderr, flush=True)

    result = history.import_history(client.session(args.session), args.log, args.map, batch=args.batch,
                                    progress=progress, source=args.source, take_over=args.take_over)
    print(file=sys.stderr)
    held = (f"the session holds all {result['held']} rows of source {result['source']!r}"
            + (f" ({result['skipped']} of them from an earlier run)" if result["skipped"] else ""))
    durable = (f"; saved to {result['saved']}" if result["saved"]
               else "; the server has no state dir, so they live in its memory only")
    print(held + durable, file=sys.stderr)
    if result["lost"]:
        print(f"WARNING: the session lost {result['lost']} of the rows sent (tcrl-server restarted from an older "
              f"checkpoint); they were sent again", file=sys.stderr)
    return {"session": args.session, **result}


def train_offline(client, args):
    """tcrl train-offline: asks for the gradient steps and, unless --no-wait, waits for them
    with a progress line on stderr."""
    started = time.monotonic()

    def progress(done, total):
        rate = done / max(time.monotonic() - started, 1e-9)
        print(f"\rgradient steps {done}/{total} ({rate:.0f}/s)", end="", file=sys.stderr, flush=True)

    reply = client.session(args.session).train_offline(args.gradient_steps, wait=not args.no_wait,
                                                       progress=None if args.no_wait else progress)
    if not args.no_wait:
        print(file=sys.stderr)
    return reply


def export(client, session_id, path, best=False):
    """Writes the session's policy (with best, its kept best) to path (ONNX for .onnx);
    returns what was written."""
    policy = client.session(session_id).export(best=best)
    if path.endswith(".onnx"):
        policy.to_onnx(path)
        written = "onnx"
    else:
        policy.save(path)
        written = "tcrl-policy"
    return {"session": session_id, "path": path, "format": written, "algo": policy.algo,
            "env_steps": policy.env_steps}


def parse_settings(pairs):
    """KEY=VALUE arguments as a settings map: values that parse as JSON (true, 5e-4) are
    those, others stay text (linear, none). Raises ValueError on an argument without '='."""
    settings = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"expected KEY=VALUE, got {pair!r}")
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        if not isinstance(value, (bool, int, float, str)):
            value = text
        settings[key] = value
    return settings


def stats(client, args):
    """The stats reply, its returns cut to what was asked for (none by default)."""
    fields = {"session": args.session}
    if args.history is not None:
        fields["last_episodes"] = args.history
    elif args.since is not None:
        fields["since_episode"] = args.since
    elif not args.returns:
        fields["last_episodes"] = 0
    reply = client.request("stats", **fields)
    if args.history is None and args.since is None:
        reply["stats"].pop("history", None)
        if not args.returns:
            reply["stats"].pop("returns", None)
    return reply


def main(argv=None):
    args = make_parser().parse_args(argv)
    try:
        with Client(args.endpoint, timeout=args.timeout, retries=args.retries, server_key=args.server_key,
                    client_key=args.client_key) as client:
            if args.command == "hello":
                reply = client.hello()
            elif args.command == "list":
                reply = client.list()
                if not args.settings:
                    for session in reply:
                        session.pop("config", None)
            elif args.command == "export":
                reply = export(client, args.session, args.path, best=args.best)
            elif args.command == "rollback":
                reply = client.session(args.session).rollback(args.to)
            elif args.command == "stats":
                reply = stats(client, args)
            elif args.command == "configure":
                reply = client.session(args.session).configure(**parse_settings(args.settings))
            elif args.command == "import":
                reply = import_log(client, args)
            elif args.command == "train-offline":
                reply = train_offline(client, args)
            elif args.command == "watch":
                return watch_view.watch(client, interval=args.interval)
            else:
                reply = client.request(args.command, session=args.session)
    except (TcrlError, OSError, ImportError, ValueError) as e:  # a refusal, a file, no onnx package, a bad key
        print(f"tcrl {args.command}: {e}", file=sys.stderr)
        return 1
    print(json.dumps(reply, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
