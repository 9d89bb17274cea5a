"""tcrl watch: a live terminal view of every session of a server, redrawn every few
seconds until Ctrl-C: env and gradient steps per second, the last-100 mean return with a
sparkline of the last 100 returns, the smoothed losses, the learner lag, the actors and how
the inputs are scaled (grad/s reads "off" for a session whose learning is switched off by
configure; "warm-up" while a session gathers its input statistics; a "!" after the scaling
marks a session that said something of its inputs, printed in full under the table).
The most recently active sessions come first; a session idle for more than IDLE_SECONDS
shows 0 steps per second (the server's rates are over the last minute). Columns that do
not fit the terminal's width are left out, the least needed first. Each refresh costs one
list and one small stats request per session."""
import math
import shutil
import sys
import time

SPARK = "▁▂▃▄▅▆▇█"
IDLE_SECONDS = 10


def sparkline(values, width=24):
    """The values (oldest first) as a line of block characters, averaged into width bins."""
    values = [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    if not values:
        return ""
    bins = min(width, len(values))
    means = []
    for b in range(bins):
        part = values[b * len(values) // bins:(b + 1) * len(values) // bins]
        means.append(sum(part) / len(part))
    low, high = min(means), max(means)
    if high == low:
        return SPARK[len(SPARK) // 2] * bins
    return "".join(SPARK[min(len(SPARK) - 1, int((m - low) / (high - low) * len(SPARK)))] for m in means)


def _number(value, digits=1):
    if value is None:
        return "-"
    if abs(value) >= 1e5 or (value != 0 and abs(value) < 1e-3):
        return f"{value:.2e}"
    return f"{value:.{digits}f}"


def _ago(seconds):
    if seconds < 120:
        return f"{seconds:.0f}s"
    if seconds < 7200:
        return f"{seconds / 60:.0f}m"
    return f"{seconds / 3600:.1f}h"


def _inputs(stats):
    inputs = stats.get("inputs", {})
    text = inputs.get("scaled_as", inputs.get("obs_scaling", ""))
    if inputs.get("warming_up"):
        text += " warm-up"
    return text + ("!" if stats.get("input_warning") else "")


def _guards(stats):
    """What the guard rails did (clipped, held, fallback steps) and how much was learned
    from applied actions (shadow mode, fallbacks), with how often the agent agreed."""
    guards, applied = stats.get("guards", {}), stats.get("applied_actions", {})
    parts = []
    if guards.get("config") or guards.get("fallback_steps"):
        parts.append(f"clip {guards.get('clipped', 0)} hold {guards.get('held', 0)} fallback {guards.get('fallback_steps', 0)}")
    if applied.get("steps"):
        parts.append(f"applied {applied['steps']} ({applied.get('agreed', 0) / applied['steps']:.0%} agreed)")
    return "; ".join(parts)


def _best(stats):
    """The kept best policy's evaluation mean (its rounds'), starred while it acts."""
    evaluation = stats.get("evaluation") or {}
    best = evaluation.get("best")
    if not best:
        return ""
    return _number(best.get("mean_return")) + (" *" if evaluation.get("acting") == "best" else "")


HEADER = ["name", "session", "algo", "env steps", "env/s", "grad/s", "mean100", "best eval", "last 100 returns",
          "td loss", "tc loss", "lag", "actors / idle", "inputs", "guards / applied"]
# The columns left out first when the table is wider than the terminal, in that order.
DROPPED_FIRST = ["session", "tc loss", "lag", "inputs", "grad/s", "best eval", "last 100 returns", "td loss",
                 "actors / idle", "guards / applied"]


def session_rows(client, now=None):
    """One row of text fields per session the client may reach, the most recently active first."""
    rows = []
    now = time.time() if now is None else now
    for entry in client.list():
        if entry.get("restoring"):
            rows.append((math.inf, [entry["session"], "(restoring)"] + [""] * (len(HEADER) - 2)))
            continue
        try:
            stats = client.request("stats", session=entry["session"], last_episodes=100)["stats"]
        except Exception as e:  # closed between list and stats, say: shown, not fatal
            rows.append((math.inf, [entry["session"], f"({e})"] + [""] * (len(HEADER) - 2)))
            continue
        summary = stats.get("summary", {})
        idle = max(0.0, now - (stats.get("last_active_at") or now))
        env_rate = 0.0 if idle > IDLE_SECONDS else summary.get("env_steps_per_s")
        grad_rate = 0.0 if idle > IDLE_SECONDS and not stats.get("pending_transitions") else summary.get(
            "gradient_steps_per_s")
        row = [stats.get("name") or entry["session"], entry["session"], stats.get("algo", ""),
               str(stats.get("env_steps", "")), _number(env_rate, 0),
               _number(grad_rate, 0) if stats.get("learning", True) else "off",
               _number(summary.get("mean_return_100")), _best(stats),
               sparkline(stats.get("returns", []), width=16), _number(summary.get("td_loss"), 4),
               _number(summary.get("tc_loss"), 4), str(stats.get("pending_transitions", "")),
               f"{stats.get('actors', '')} / {_ago(idle)}", _inputs(stats), _guards(stats)]
        if stats.get("input_warning"):
            row.append(stats["input_warning"])  # not a column: printed under the table
        rows.append((idle, row))
    rows.sort(key=lambda r: r[0])  # stable: the server's order among equals
    return [row for _, row in rows]


def render(endpoint, rows, width=None):
    """The screen: a title line and the table, columns padded to their widest cell, those
    that do not fit in width characters (default: the terminal's) left out."""
    width = shutil.get_terminal_size((100, 24)).columns if width is None else width
    table = [HEADER] + rows
    widths = {c: max(len(str(row[i])) for row in table) for i, c in enumerate(HEADER)}
    shown = list(HEADER)
    for column in DROPPED_FIRST:
        if sum(widths[c] for c in shown) + 2 * (len(shown) - 1) <= width:
            break
        shown.remove(column)
    index = [HEADER.index(c) for c in shown]
    lines = [f"tcrl watch  {endpoint}  {time.strftime('%H:%M:%S')}  {len(rows)} sessions  (Ctrl-C to stop)", ""]
    for row in table:
        lines.append("  ".join(str(row[i]).ljust(widths[HEADER[i]]) for i in index).rstrip())
    notes = [f"! {row[0]}: {row[len(HEADER)]}" for row in rows if len(row) > len(HEADER)]
    if notes:
        lines += [""] + notes
    return "\n".join(lines)


def watch(client, interval=2.0, stream=None, refreshes=None):
    """Redraws the view every interval seconds until Ctrl-C (or refreshes times)."""
    stream = sys.stdout if stream is None else stream
    terminal = bool(getattr(stream, "isatty", None) and stream.isatty())
    done = 0
    try:
        while refreshes is None or done < refreshes:
            screen = render(client.endpoint, session_rows(client))
            stream.write(("\x1b[H\x1b[2J" if terminal else "") + screen + "\n")
            stream.flush()
            done += 1
            if refreshes is None or done < refreshes:
                time.sleep(interval)
    except KeyboardInterrupt:
        stream.write("\n")
    return 0
