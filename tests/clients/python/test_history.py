"""tcrl import: a trend log and its map become transitions; every malformed row is named
before anything is sent; the session keeps how many of a source's rows it holds, so a
rerun, a retry, a concurrent import or a restart from an older checkpoint learns no row
twice and loses none."""
import json
import os
import shutil
import subprocess
import sys

import pytest

import tcrl
from tcrl import history

MAP = """time = "time"
step = 900
observation = ["T_zone", "price"]
reward = "-(cost + 4*max(0, T_zone - 24))"
[action]
discrete = { column = "setpoint", values = [0.95, 1.0, 1.05] }
continuous = ["valve"]
"""


def write(tmp_path, rows, map_text=MAP):
    log = tmp_path / "trend.csv"
    log.write_text("time,T_zone,price,setpoint,valve,cost\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    plan = tmp_path / "map.toml"
    plan.write_text(map_text)
    return str(log), str(plan)


ROWS = [(900 * t, 22 + 0.5 * t, 0.2, [0.95, 1.0, 1.05][t % 3], 0.1 * t - 0.5, 0.3 + 0.01 * t) for t in range(10)]


@pytest.fixture
def client(endpoint):
    with tcrl.Client(endpoint) as c:
        yield c


def hybrid(client):
    return client.create_session("tc-hybrid", obs_dim=2, action={"n": 3, "low": [-1.0], "high": [1.0]}, seed=1)


def test_a_trend_log_becomes_transitions_and_a_second_run_goes_on_from_the_first(client, tmp_path):
    log, plan = write(tmp_path, ROWS)
    transitions = history.read_transitions(log, plan)
    assert len(transitions) == 9
    first = transitions[0]
    assert first["obs"] == [22.0, 0.2] and first["next_obs"] == [22.5, 0.2]
    assert first["action"] == (0, [-0.5])  # setpoint 0.95 is choice 0
    assert first["reward"] == pytest.approx(-0.31)  # read from the row that ends the interval
    assert transitions[-1]["truncated"] and not first["truncated"]
    assert transitions[-1]["reward"] == pytest.approx(-(0.39 + 4 * 2.5))  # 26.5 degC: 2.5 K above 24
    session = hybrid(client)
    seen = []
    assert history.import_history(session, log, plan, batch=4, progress=lambda d, n: seen.append((d, n))) == \
        {"transitions": 9, "sent": 9, "skipped": 0, "lost": 0, "source": "trend.csv", "held": 9, "saved": None}
    assert seen == [(4, 9), (8, 9), (9, 9)]
    assert session.stats()["env_steps"] == 9
    assert history.import_history(session, log, plan)["skipped"] == 9
    assert session.stats()["env_steps"] == 9  # nothing learned twice
    assert history.import_history(session, log, plan, source="trend-again")["sent"] == 9  # another name: new data
    held = {s["name"]: s for s in session.stats()["import_sources"]}
    assert held["trend.csv"]["rows"] == held["trend-again"]["rows"] == 9


def test_a_batch_sent_again_is_not_learned_twice(client, tmp_path):
    """An importer killed after a batch reached the server, before it heard so, sends it again."""
    log, plan = write(tmp_path, ROWS)
    transitions = [{k: v for k, v in t.items() if k != "line"} for t in history.read_transitions(log, plan)]
    digests = history.row_digests(transitions)
    session = hybrid(client)
    batch = {"name": "trend.csv", "first": 0, "digests": digests[1:5], "import": "run-1"}
    assert session.observe(transitions[:4], source=batch) == 4
    assert session.observe(transitions[:4], source={**batch, "import": "run-2", "take_over": True}) == 0
    assert session.stats()["env_steps"] == 4
    # A rerun goes on from row 4.
    assert history.import_history(session, log, plan, take_over=True)["skipped"] == 4
    assert session.stats()["env_steps"] == 9


def test_a_changed_log_is_refused_and_nothing_is_sent_again(client, tmp_path):
    log, plan = write(tmp_path, ROWS)
    session = hybrid(client)
    history.import_history(session, log, plan)
    fixed = list(ROWS)
    fixed[3] = (2700, 23.1, 0.2, 1.0, 0.0, 0.3)  # a row corrected after the import
    log, plan = write(tmp_path, fixed)
    with pytest.raises(history.HistoryError, match="cannot unlearn"):
        history.import_history(session, log, plan)
    assert session.stats()["env_steps"] == 9


def test_a_second_import_of_a_source_while_one_runs_is_refused(client, tmp_path):
    log, plan = write(tmp_path, ROWS)
    transitions = [{k: v for k, v in t.items() if k != "line"} for t in history.read_transitions(log, plan)]
    digests = history.row_digests(transitions)
    session = hybrid(client)
    session.observe(transitions[:4], source={"name": "trend.csv", "first": 0, "digests": digests[1:5], "import": "run-1"})
    with pytest.raises(tcrl.BadField, match="being imported by another import"):
        history.import_history(session, log, plan)
    assert session.stats()["env_steps"] == 4


def test_a_server_restarted_from_an_older_checkpoint_gets_the_rows_it_lost(start_server, tmp_path):
    state = tmp_path / "state"
    endpoint = start_server("--state-dir", str(state))
    log, plan = write(tmp_path, ROWS)
    transitions = [{k: v for k, v in t.items() if k != "line"} for t in history.read_transitions(log, plan)]
    digests = history.row_digests(transitions)
    with tcrl.Client(endpoint) as client:
        session = hybrid(client)
        source = {"name": "trend.csv", "import": "run-1"}
        session.observe(transitions[:4], source={**source, "first": 0, "digests": digests[1:5]})
        session.save()
        older = tmp_path / "older"
        shutil.copytree(state, older)  # what a kill -9 now leaves
        session.observe(transitions[4:8], source={**source, "first": 4, "digests": digests[5:9]})
        session_id = session.id
    endpoint = start_server("--state-dir", str(older))
    with tcrl.Client(endpoint) as client:
        session = client.session(session_id)
        assert history.held_rows(session, "trend.csv")["rows"] == 4
        # The importer that was sending goes on at row 8; the session says where to go on from.
        with pytest.raises(tcrl.BadField, match="send from row 4"):
            session.observe(transitions[8:], source={**source, "first": 8, "digests": digests[9:10]})
        result = history.import_history(session, log, plan, take_over=True)
        assert result["skipped"] == 4 and result["held"] == 9 and result["saved"]
        assert session.stats()["env_steps"] == 9


def test_a_gap_in_the_log_ends_the_episode_before_it(tmp_path):
    rows = ROWS[:4] + [(r[0] + 3600,) + r[1:] for r in ROWS[4:]]  # an hour missing after row 4
    log, plan = write(tmp_path, rows)
    transitions = history.read_transitions(log, plan)
    assert len(transitions) == 8  # the pair across the gap is no transition
    assert [t["truncated"] for t in transitions] == [False, False, True, False, False, False, False, True]


@pytest.mark.parametrize("edit, message", [
    (lambda rows: rows.__setitem__(3, (2700, "warm", 0.2, 1.0, 0.0, 0.3)), "trend.csv:5: column T_zone: 'warm' is not a number"),
    (lambda rows: rows.__setitem__(3, (2700, 23.0, 0.2, 0.975, 0.0, 0.3)), "trend.csv:5: column setpoint: 0.975 is none of"),
    (lambda rows: rows.__setitem__(3, (100, 23.0, 0.2, 1.0, 0.0, 0.3)), "trend.csv:5: column time: time does not go forward"),
    (lambda rows: rows.__setitem__(3, (2700, 23.0, 0.2, 1.0, 0.0, "nan")), "trend.csv:5: column cost: 'nan' is not finite"),
])
def test_every_malformed_row_is_named_and_nothing_is_sent(client, tmp_path, edit, message):
    rows = list(ROWS)
    edit(rows)
    log, plan = write(tmp_path, rows)
    session = hybrid(client)
    with pytest.raises(history.HistoryError, match=message.replace(".", r"\.")):
        history.import_history(session, log, plan)
    assert session.stats()["env_steps"] == 0


@pytest.mark.parametrize("change, message", [
    (('"T_zone", "price"', '"T_zon", "price"'), "no column 'T_zon' \\(near: T_zone"),
    (("-(cost + 4*max(0, T_zone - 24))", "-(cost + 4*"), "does not parse"),
    (("-(cost + 4*max(0, T_zone - 24))", "-(cost + __import__('os'))"), "calls something other than"),
    (("-(cost + 4*max(0, T_zone - 24))", "-(costs)"), "uses costs, which is no column of the log"),
    (("step = 900", "steps = 900"), "no key 'steps'"),
])
def test_a_bad_map_is_refused_with_the_fault(tmp_path, change, message):
    log, plan = write(tmp_path, ROWS, MAP.replace(*change))
    with pytest.raises(history.HistoryError, match=message):
        history.read_transitions(log, plan)


def test_the_command_line_imports_with_a_progress_line(endpoint, tmp_path):
    log, plan = write(tmp_path, ROWS)
    with tcrl.Client(endpoint) as client:
        session = hybrid(client)
        env = {**os.environ, "PYTHONPATH": os.path.join(os.path.dirname(tcrl.__file__), "..")}
        done = subprocess.run([sys.executable, "-m", "tcrl", "--endpoint", endpoint, "import", session.id, log,
                               "--map", plan], capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stderr
        assert json.loads(done.stdout) == {"session": session.id, "transitions": 9, "sent": 9, "skipped": 0, "lost": 0,
                                           "source": "trend.csv", "held": 9, "saved": None}
        assert "imported 9/9 transitions" in done.stderr
        assert "the session holds all 9 rows of source 'trend.csv'" in done.stderr and "no state dir" in done.stderr
        bad = subprocess.run([sys.executable, "-m", "tcrl", "--endpoint", endpoint, "import", session.id, log,
                              "--map", log], capture_output=True, text=True, env=env)
        assert bad.returncode == 1 and "not valid TOML" in bad.stderr


def test_train_offline_runs_gradient_steps_on_the_imported_history(client, tmp_path):
    session = client.create_session(algo="dqn", obs_dim=2, action={"n": 3}, config={"learning_starts": 50})
    session.observe([{"obs": [i / 100, 0.0], "action": i % 3, "reward": 1.0, "next_obs": [(i + 1) / 100, 0.0]}
                     for i in range(100)])
    online = session.stats()["gradient_steps"]
    seen = []
    reply = session.train_offline(250, progress=lambda done, total: seen.append((done, total)))
    assert reply["changes"][0]["name"] == "train_offline"
    stats = session.stats()
    assert stats["gradient_steps"] == online + 250 and stats["gradient_steps_owed"] == 0 and stats["env_steps"] == 100
    assert seen[-1] == (250, 250)
    with pytest.raises(ValueError):
        session.train_offline(0)
    session.configure(learning=False)
    with pytest.raises(tcrl.BadField, match="learning is off"):
        session.train_offline(10)
