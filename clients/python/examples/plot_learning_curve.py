#!/usr/bin/python3
"""Saves a session's learning curve as a PNG: every episode return the server kept (the
last 10 000 of all actor streams, in the order they ended) and their running mean.

    clients/python/examples/plot_learning_curve.py SESSION curve.png [--endpoint E] [--window 10]
"""
import argparse
import sys

import numpy as np

import tcrl

try:
    import matplotlib
except ModuleNotFoundError:
    sys.exit("plot_learning_curve.py needs matplotlib: apt-get install python3-matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after choosing the backend)


def running_mean(values, window):
    """Mean of each value and the up to window-1 before it."""
    sums = np.cumsum(np.insert(np.asarray(values, dtype=float), 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (sums[1:] - sums[np.arange(1, len(values) + 1) - counts]) / counts


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("session", help="session id (see tcrl.Client.list or the server's list op)")
    parser.add_argument("png", help="output PNG file")
    parser.add_argument("--endpoint", default=None,
                        help="tcrl-server endpoint (default: $TCRL_ENDPOINT, else tcp://127.0.0.1:5555)")
    parser.add_argument("--window", type=int, default=10, help="episodes in the running mean")
    args = parser.parse_args()
    try:
        with tcrl.Client(args.endpoint) as client:
            stats = client.session(args.session).stats()
    except tcrl.TcrlError as e:
        print(f"plot_learning_curve.py: {e}", file=sys.stderr)
        return 1
    returns = stats["returns"]
    if not returns:
        print(f"session {args.session} has no finished episodes yet", file=sys.stderr)
        return 1
    episodes = np.arange(1, len(returns) + 1)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(episodes, returns, lw=0.8, alpha=0.5, label="episode return")
    ax.plot(episodes, running_mean(returns, args.window), lw=2, label=f"mean of last {args.window}")
    ax.set_xlabel("episode")
    ax.set_ylabel("return")
    title = f"{stats.get('algo', '')} session {args.session}"
    ax.set_title(title + (f" ({stats['name']})" if stats.get("name") else "") +
                 f"\n{stats['env_steps']} env steps, {stats['gradient_steps']} gradient steps", fontsize=10)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.png, dpi=100)
    print(f"wrote {args.png}: {len(returns)} episodes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
