"""Historical plant data as transitions: a building management system's trend log (a CSV
file: a time column, the signals, the actions the incumbent took) and a map (TOML) that
names, by column, the observation, the action and the reward, become ``observe`` requests.

The map::

    time = "time"            # optional: a column of seconds; rows must go forward in time
    step = 900               # optional, with time: a longer gap between rows ends the episode
    episode_rows = 96        # optional: rows per episode (the last transition of each is truncated)
    observation = ["T_zone_1", "T_zone_2", "load_1", "load_2", "price"]
    reward = "-(cost + 4*violation)"   # a column, or a formula over the next row's columns
    [action]
    discrete = { column = "setpoint_factor", values = [0.95, 0.975, 1.0, 1.025, 1.05] }
    continuous = ["valve_1", "valve_2"]

Row t and row t+1 make the transition (obs of row t, the action of row t, the reward of
row t+1: what the interval's action earned, read from the row that ends it, obs of row t+1).
A discrete action's column holds the value the input had; it must be one of ``values``
(within 1e-6), and its index is the action. Formulas take numbers, column names (those
that are Python identifiers), ``+ - * / ** %``, comparisons, ``and``, ``or``, ``not``,
``a if c else b`` and ``min``, ``max``, ``abs``, ``sqrt``, ``exp``, ``log``; the arithmetic
and the functions read as in tcrl-fmu's maps, conditions in Python's words.

Every row is read and checked before anything is sent: a malformed one raises HistoryError
with the file, the line, the column and the value, and nothing is imported.
"""
import ast
import csv
import hashlib
import json
import math
import os
import secrets

try:
    import tomllib
except ImportError:  # Python before 3.11
    tomllib = None


class HistoryError(ValueError):
    """A trend log or its map that cannot be imported; the message names the file, the line
    and the fault."""


_FUNCTIONS = {"min": min, "max": max, "abs": abs, "sqrt": math.sqrt, "exp": math.exp, "log": math.log}
_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b, ast.Mod: lambda a, b: a % b}
_COMPARE = {ast.Lt: lambda a, b: a < b, ast.LtE: lambda a, b: a <= b, ast.Gt: lambda a, b: a > b,
            ast.GtE: lambda a, b: a >= b, ast.Eq: lambda a, b: a == b, ast.NotEq: lambda a, b: a != b}


class Formula:
    """A formula over a row's columns, parsed once; only the node kinds listed above."""

    def __init__(self, text, columns, where):
        self.text = text
        try:
            self._tree = ast.parse(text, mode="eval").body
        except SyntaxError as e:
            raise HistoryError(f"{where}: {text!r} does not parse: {e.msg}") from None
        self.names = set()
        self._check(self._tree, columns, where)

    def _check(self, node, columns, where):
        if isinstance(node, ast.Name):
            if node.id not in columns:
                near = sorted(columns, key=lambda c: _distance(c, node.id))[:3]
                raise HistoryError(f"{where}: {self.text!r} uses {node.id}, which is no column of the log "
                                   f"(near: {', '.join(near)})")
            self.names.add(node.id)
            return
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS or node.keywords:
                raise HistoryError(f"{where}: {self.text!r} calls something other than "
                                   f"{', '.join(sorted(_FUNCTIONS))}")
            for arg in node.args:
                self._check(arg, columns, where)
            return
        allowed = (ast.Constant, ast.BinOp, ast.UnaryOp, ast.Compare, ast.BoolOp, ast.IfExp)
        if not isinstance(node, allowed) or (isinstance(node, ast.Constant) and not isinstance(node.value, (int, float))):
            raise HistoryError(f"{where}: {self.text!r} holds {type(node).__name__}, which a formula does not take")
        if isinstance(node, ast.BinOp) and type(node.op) not in _BINARY:
            raise HistoryError(f"{where}: {self.text!r} uses an operator a formula does not take")
        for child in ast.iter_child_nodes(node):
            if not isinstance(child, (ast.operator, ast.unaryop, ast.cmpop, ast.boolop)):
                self._check(child, columns, where)

    def __call__(self, row):
        return float(self._eval(self._tree, row))

    def _eval(self, node, row):
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name):
            return row[node.id]
        if isinstance(node, ast.BinOp):
            return _BINARY[type(node.op)](self._eval(node.left, row), self._eval(node.right, row))
        if isinstance(node, ast.UnaryOp):
            value = self._eval(node.operand, row)
            return -value if isinstance(node.op, ast.USub) else (not value) if isinstance(node.op, ast.Not) else value
        if isinstance(node, ast.Compare):
            left = self._eval(node.left, row)
            for op, right_node in zip(node.ops, node.comparators):
                right = self._eval(right_node, row)
                if not _COMPARE[type(op)](left, right):
                    return 0.0
                left = right
            return 1.0
        if isinstance(node, ast.BoolOp):
            values = [self._eval(v, row) for v in node.values]
            return float(all(values) if isinstance(node.op, ast.And) else any(values))
        if isinstance(node, ast.IfExp):
            return self._eval(node.body, row) if self._eval(node.test, row) else self._eval(node.orelse, row)
        return _FUNCTIONS[node.func.id](*(self._eval(a, row) for a in node.args))


def _distance(a, b):
    row = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        previous, row[0] = row[0], i
        for j, cb in enumerate(b, 1):
            previous, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, previous + (ca.lower() != cb.lower()))
    return row[-1]


def read_map(path, columns):
    """The map at path, checked against the log's columns. Raises HistoryError."""
    if tomllib is None:
        raise HistoryError("reading a map needs Python 3.11's tomllib")
    try:
        with open(path, "rb") as f:
            m = tomllib.load(f)
    except OSError as e:
        raise HistoryError(f"{path}: cannot read the map: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise HistoryError(f"{path}: not valid TOML: {e}") from None
    known = {"time", "step", "episode_rows", "observation", "reward", "action"}
    for key in m:
        if key not in known:
            raise HistoryError(f"{path}: the map has no key {key!r} (it takes {', '.join(sorted(known))})")

    def column(name, role):
        if not isinstance(name, str) or name not in columns:
            near = sorted(columns, key=lambda c: _distance(c, str(name)))[:3]
            raise HistoryError(f"{path}: {role}: the log has no column {name!r} (near: {', '.join(near)})")
        return name

    observation = m.get("observation")
    if not isinstance(observation, list) or not observation:
        raise HistoryError(f"{path}: observation must be a non-empty list of columns")
    action = m.get("action")
    if not isinstance(action, dict) or not (set(action) & {"discrete", "continuous"}) or set(action) - {"discrete", "continuous"}:
        raise HistoryError(f"{path}: [action] needs discrete, continuous or both, and nothing else")
    discrete = action.get("discrete")
    if discrete is not None:
        if not isinstance(discrete, dict) or set(discrete) != {"column", "values"} or not isinstance(discrete["values"], list) \
                or len(discrete["values"]) < 2 or not all(isinstance(v, (int, float)) for v in discrete["values"]):
            raise HistoryError(f"{path}: action.discrete must be {{ column = \"...\", values = [at least two numbers] }}")
        column(discrete["column"], "action.discrete")
    continuous = action.get("continuous", [])
    if not isinstance(continuous, list):
        raise HistoryError(f"{path}: action.continuous must be a list of columns")
    if not isinstance(m.get("reward"), str):
        raise HistoryError(f"{path}: reward must be a column or a formula (a string)")
    for key in ("step", "episode_rows"):
        if key in m and (not isinstance(m[key], (int, float)) or isinstance(m[key], bool) or m[key] <= 0):
            raise HistoryError(f"{path}: {key} must be a positive number")
    if "step" in m and "time" not in m:
        raise HistoryError(f"{path}: step needs a time column (time = \"...\")")
    return {"time": column(m["time"], "time") if "time" in m else None, "step": m.get("step"),
            "episode_rows": int(m["episode_rows"]) if "episode_rows" in m else None,
            "observation": [column(c, "observation") for c in observation],
            "discrete": discrete, "continuous": [column(c, "action.continuous") for c in continuous],
            "reward": Formula(m["reward"], set(columns), f"{path}: reward")}


def read_transitions(csv_path, map_path):
    """Every transition of the log, checked row by row before any is returned. Raises
    HistoryError naming the file, the line, the column and the value."""
    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise HistoryError(f"{csv_path}: cannot read the log: {e.strerror}") from None
    if not rows:
        raise HistoryError(f"{csv_path}: is empty; it needs a header row of column names")
    header = [name.strip() for name in rows[0]]
    m = read_map(map_path, header)
    needed = set(m["observation"]) | set(m["continuous"]) | m["reward"].names
    needed |= {m["discrete"]["column"]} if m["discrete"] else set()
    needed |= {m["time"]} if m["time"] else set()
    parsed = []  # (line, {column: value})
    for line, cells in enumerate(rows[1:], start=2):
        if not cells or all(not c.strip() for c in cells):
            continue
        if len(cells) != len(header):
            raise HistoryError(f"{csv_path}:{line}: has {len(cells)} cells, the header {len(header)}")
        values = {}
        for name in needed:
            text = cells[header.index(name)].strip()
            try:
                value = float(text)
            except ValueError:
                raise HistoryError(f"{csv_path}:{line}: column {name}: {text!r} is not a number") from None
            if not math.isfinite(value):
                raise HistoryError(f"{csv_path}:{line}: column {name}: {text!r} is not finite")
            values[name] = value
        parsed.append((line, values))
    if len(parsed) < 2:
        raise HistoryError(f"{csv_path}: needs at least two rows to make a transition")

    def action_of(line, values):
        continuous = [values[c] for c in m["continuous"]]
        if m["discrete"] is None:
            return continuous
        value = values[m["discrete"]["column"]]
        choices = m["discrete"]["values"]
        index = min(range(len(choices)), key=lambda k: abs(choices[k] - value))
        if abs(choices[index] - value) > 1e-6:
            raise HistoryError(f"{csv_path}:{line}: column {m['discrete']['column']}: {value:g} is none of "
                               f"{', '.join(f'{v:g}' for v in choices)}")
        return (index, continuous) if continuous else index

    transitions = []
    in_episode = 0
    for (line, row), (next_line, next_row) in zip(parsed, parsed[1:]):
        if m["time"] is not None:
            gap = next_row[m["time"]] - row[m["time"]]
            if gap <= 0:
                raise HistoryError(f"{csv_path}:{next_line}: column {m['time']}: time does not go forward")
            if m["step"] is not None and gap > 1.5 * m["step"]:
                if transitions:
                    transitions[-1]["truncated"] = True  # the log has a hole: the episode ends before it
                in_episode = 0
                continue
        try:
            reward = m["reward"](next_row)
        except (ArithmeticError, ValueError) as e:
            raise HistoryError(f"{csv_path}:{next_line}: reward {m['reward'].text!r}: {e}") from None
        if not math.isfinite(reward):
            raise HistoryError(f"{csv_path}:{next_line}: reward {m['reward'].text!r} is {reward}")
        in_episode += 1
        truncated = m["episode_rows"] is not None and in_episode >= m["episode_rows"]
        if truncated:
            in_episode = 0
        transitions.append({"obs": [row[c] for c in m["observation"]], "action": action_of(line, row), "reward": reward,
                            "next_obs": [next_row[c] for c in m["observation"]], "truncated": truncated,
                            "line": next_line})
    transitions[-1]["truncated"] = True  # the log ends: the plant went on
    return transitions


def row_digests(transitions):
    """The digests of a log's first rows, for the session to keep with what it learned:
    digests[i] covers rows 0 to i - 1 (digests[0] is empty), a SHA-256 chain over each row's
    transition as canonical JSON. Two logs have the same digest at i exactly when their
    first i rows make the same transitions."""
    digests = [""]
    for t in transitions:
        row = json.dumps([t["obs"], t["action"], t["reward"], t["next_obs"], bool(t.get("terminated", False)),
                          bool(t.get("truncated", False))], separators=(",", ":"))
        digests.append(hashlib.sha256((digests[-1] + row).encode()).hexdigest())
    return digests


def held_rows(session, source):
    """What the session holds of source, as the server keeps it (stats' import_sources):
    {"rows", "verified_rows", "digest"}, all zero or empty for a source it never learned from."""
    for held in session.stats(last_episodes=0).get("import_sources", []):
        if held["name"] == source:
            return held
    return {"name": source, "rows": 0, "verified_rows": 0, "digest": ""}


def _resume_point(held, digests, source, csv_path):
    """The row to go on from: what the session holds of source, once its digest says those
    rows are this log's. Raises HistoryError when they are not."""
    rows, verified = held["rows"], held["verified_rows"]
    total = len(digests) - 1
    if rows > total:
        raise HistoryError(f"{csv_path}: the session holds {rows} rows of source {source!r}, and this log makes only "
                           f"{total}: it is another log. Import it under a name of its own (--source NAME)")
    if digests[verified] != held["digest"]:
        raise HistoryError(f"{csv_path}: the session learned {verified} rows of source {source!r}, and this log's "
                           f"first {verified} are not those (the log changed since, or it is another log). A session "
                           f"cannot unlearn rows: import this log under a name of its own (--source NAME) to learn it "
                           f"as new data, into a new session if the old rows were wrong")
    return rows


def import_history(session, csv_path, map_path, batch=1000, progress=None, source=None, take_over=False, save=True):
    """Reads and checks the whole log (read_transitions), then sends its transitions to
    ``session`` with ``observe``, ``batch`` at a time, as rows of ``source`` (default: the
    log's file name). The session keeps, with what it learned, how many of the source's rows
    it holds and their digest (row_digests), in its checkpoints too: a rerun, a retried
    batch or a server restarted from an older checkpoint goes on from what the session
    holds, so nothing is sent twice and nothing is lost; a log whose first rows changed
    since is refused (HistoryError). A second import of the same source while one runs is
    refused by the server (tcrl.BadField) unless ``take_over``. With ``save`` the session is
    checkpointed at the end, when the server has a state dir. ``progress(done, total)`` is
    called after each batch. Returns {"transitions", "sent", "skipped", "lost", "source",
    "held", "saved"}: skipped is the rows an earlier run had brought, lost the rows sent again
    because the session lost them (a restart from an older checkpoint), held the rows the
    session holds at the end, saved the checkpoint's path (None without a state dir, or
    without ``save``)."""
    from .errors import BadField, Unavailable
    transitions = read_transitions(csv_path, map_path)
    source = source or os.path.basename(csv_path)
    digests = row_digests(transitions)
    run = secrets.token_hex(8)
    done = skipped = _resume_point(held_rows(session, source), digests, source, csv_path)
    resyncs = lost = 0
    while done < len(transitions):
        chunk = transitions[done:done + batch]
        batch_source = {"name": source, "first": done, "digests": digests[done + 1:done + 1 + len(chunk)],
                        "import": run, "take_over": take_over}
        try:
            session.observe([{k: v for k, v in t.items() if k != "line"} for t in chunk], source=batch_source)
        except BadField as e:
            # The session holds another count of the source's rows than this run sent (a server
            # restarted from an older checkpoint): go on from what it holds.
            if "send from row" not in e.message or resyncs >= 10:
                raise
            resyncs += 1
            held_now = _resume_point(held_rows(session, source), digests, source, csv_path)
            lost += max(0, done - held_now)
            done = held_now
            continue
        done += len(chunk)
        if progress is not None:
            progress(done, len(transitions))
    held = held_rows(session, source)
    if held["rows"] != len(transitions) or held["digest"] != digests[-1]:
        raise HistoryError(f"{csv_path}: after the import the session holds {held['rows']} of the log's "
                           f"{len(transitions)} rows: run the import again to go on")
    saved = None
    if save:
        try:
            saved = session.save()["path"]
        except Unavailable as e:
            if "state-dir" not in e.message and "state dir" not in e.message:
                raise
    return {"transitions": len(transitions), "sent": len(transitions) - skipped, "skipped": skipped, "lost": lost,
            "source": source, "held": held["rows"], "saved": saved}
