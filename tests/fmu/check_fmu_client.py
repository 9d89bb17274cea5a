#!/usr/bin/python3
"""End-to-end check of tcrl-fmu: --describe and --simulate without a server; bad flags,
FMUs and maps refused with exit status 2 and the file named; the cooling FMU learning
through tcrl-server, and an mpc session planning with a map's boundary inputs as its
forecast; an FMU that crashes the process ends the client with exit status 3
and a message, while the server keeps serving and the session resumes with --session; an
FMU that overflows its stack or calls exit() ends it with status 3, one that hangs with
status 4 after --step-timeout, and Ctrl-C or SIGTERM with the signal, each with a message
and no unpacked FMU left behind; an archive that unpacks past --max-unpacked-mb is refused
before anything is written (--describe unpacks nothing), and so is a modelIdentifier that
is a path.

Usage: check_fmu_client.py BIN_DIR COOLING_FMU COOLING_MAP FAULTY_SO
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import zipfile

FAULTY_DESCRIPTION = """<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="faulty" guid="{faulty}">
  <CoSimulation modelIdentifier="faulty"/>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="1"/>
  <ModelVariables>
    <ScalarVariable name="fault" valueReference="1" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="fault_step" valueReference="2" causality="parameter" variability="fixed"><Integer start="5"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="3" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="4" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="5" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
"""


def faulty_map(fault, fault_step):
    return f"""step = 1.0
episode_steps = 50
reward = "-y*y"
observation = [ {{ name = "y", range = [-10, 10] }} ]
[action]
discrete = {{ name = "u", values = [-1.0, 0.0, 1.0] }}
[parameters]
fault = {fault}
fault_step = {fault_step}
"""


def valve_map(csv):
    """The cooling FMU with its valves driven from a file; the session sets the set-point."""
    return f"""step = 900.0
episode_steps = 96
reward = "-(cost + 4*violation)"
observation = [ {{ name = "T_zone_1", range = [18.0, 27.0] }}, {{ name = "valve_1", range = [-1, 1] }} ]
[action]
discrete = {{ name = "setpoint_factor", values = [0.95, 0.975, 1.0, 1.025, 1.05] }}
[parameters]
seed = "episode-seed"
[boundary]
file = "{csv}"
episode_start = "drawn"
forecast_error = {{ valve_1 = 0.1 }}
[planner]
comfort = [ {{ name = "T_zone_1", low = 21.0, high = 24.0, price = 1.0 }} ]
"""


def ask_session(endpoint, session, expression):
    """What expression (over a tcrl.Client c and the session id sid) says, through the Python package."""
    script = f"import sys, json, tcrl; c = tcrl.Client(sys.argv[1]); sid = sys.argv[2]; print(json.dumps({expression}))"
    python_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "clients", "python")
    done = subprocess.run([sys.executable, "-c", script, endpoint, session], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": python_dir}, timeout=30)
    return json.loads(done.stdout) if done.returncode == 0 else None


def session_config(bin_dir, endpoint, session):
    return ask_session(endpoint, session, "[s['config'] for s in c.list() if s['session'] == sid][0]") or {}


def session_env_steps(bin_dir, endpoint, session):
    return ask_session(endpoint, session, "c.session(sid).stats()['env_steps']")


def main():
    bin_dir, cooling_fmu, cooling_map, faulty_so = sys.argv[1:5]
    fmu = f"{bin_dir}/tcrl-fmu"
    failures = []

    def check(what, ok, detail=""):
        print(("ok   " if ok else "FAIL ") + what + ("" if ok else f"\n     {detail}"))
        if not ok:
            failures.append(what)

    def run(*args, timeout=120, env=None):
        return subprocess.run([fmu, *args], capture_output=True, text=True, timeout=timeout, env=env)

    with tempfile.TemporaryDirectory() as tmp:
        described = run("--fmu", cooling_fmu, "--describe")
        check("--describe lists the variables and prints a starter map",
              described.returncode == 0 and "setpoint_factor" in described.stdout and "observation = [" in described.stdout,
              described.stderr)
        starter = os.path.join(tmp, "starter.toml")
        with open(starter, "w") as f:
            f.write(described.stdout)  # the table comes as comments: the whole output is a map
        shown = run("--fmu", cooling_fmu, "--map", starter, "--show-config")
        check("the starter map is a map tcrl-fmu runs with", shown.returncode == 0 and "settings of tc-ddpg" in shown.stdout,
              shown.stderr)

        out_csv = os.path.join(tmp, "out.csv")
        simulated = run("--fmu", cooling_fmu, "--simulate", "--stop-time", "7200", "--output", out_csv)
        with open(out_csv) as f:
            rows = f.read().splitlines()
        check("--simulate writes a row per step after the header and t = 0",
              simulated.returncode == 0 and len(rows) == 10 and rows[0].startswith("time,T_zone_1"), simulated.stderr)

        not_zip = os.path.join(tmp, "plant.fmu")
        with open(not_zip, "w") as f:
            f.write("text")
        refused = run("--fmu", not_zip, "--map", cooling_map)
        check("a file that is not an FMU: exit 2, the file named",
              refused.returncode == 2 and not_zip in refused.stderr and "zip" in refused.stderr, refused.stderr)
        bad_map = os.path.join(tmp, "bad.toml")
        with open(bad_map, "w") as f:
            f.write(open(cooling_map).read().replace('"load_1"', '"load1"'))
        refused = run("--fmu", cooling_fmu, "--map", bad_map)
        check("a map naming a missing variable: exit 2, the line and the near names",
              refused.returncode == 2 and "bad.toml:" in refused.stderr and "load_1" in refused.stderr, refused.stderr)
        refused = run("--fmu", cooling_fmu)
        check("learning without --map: exit 2 and says so", refused.returncode == 2 and "--map" in refused.stderr,
              refused.stderr)

        faulty = os.path.join(tmp, "faulty.fmu")
        with zipfile.ZipFile(faulty, "w") as z:
            z.writestr("modelDescription.xml", FAULTY_DESCRIPTION)
            z.write(faulty_so, "binaries/linux64/faulty.so")
        crashing_map, healthy_map = os.path.join(tmp, "crash.toml"), os.path.join(tmp, "healthy.toml")
        with open(crashing_map, "w") as f:
            f.write(faulty_map(3, 30))
        with open(healthy_map, "w") as f:
            f.write(faulty_map(0, 0))

        # Misbehaving FMUs, and a stop from outside: a status of their own, a message, nothing left in TMPDIR.
        unpack_dir = os.path.join(tmp, "unpacked")
        os.mkdir(unpack_dir)
        quiet_env = {**os.environ, "TMPDIR": unpack_dir}
        simulated_csv = os.path.join(tmp, "faulty.csv")
        for fault, status, message, extra in [(5, 3, "crashed this process", []),
                                              (6, 3, "ended the process itself", []),
                                              (7, 4, "fmi2DoStep has run for more than 1 s", ["--step-timeout", "1"])]:
            ended = run("--fmu", faulty, "--simulate", "--output", simulated_csv, *extra,
                        env={**quiet_env, "TCRL_FAULTY_FAULT": str(fault)}, timeout=60)
            check(f"an FMU that {['overflows its stack', 'calls exit(0)', 'hangs'][fault - 5]} ends tcrl-fmu with "
                  f"status {status} and says so, leaving nothing unpacked",
                  ended.returncode == status and message in ended.stderr and os.listdir(unpack_dir) == [],
                  f"status {ended.returncode}, left {os.listdir(unpack_dir)}: {ended.stderr[-400:]}")
        for stop in (signal.SIGINT, signal.SIGTERM):
            running = subprocess.Popen([fmu, "--fmu", faulty, "--simulate", "--output", simulated_csv,
                                        "--step-timeout", "0"], env={**quiet_env, "TCRL_FAULTY_FAULT": "7"},
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            deadline = time.monotonic() + 30
            while not os.listdir(unpack_dir) and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(0.2)  # into the hung step
            running.send_signal(stop)
            _, err = running.communicate(timeout=30)
            check(f"{stop.name} stops tcrl-fmu, which says so and removes the unpacked FMU",
                  running.returncode == -stop and os.listdir(unpack_dir) == [] and stop.name in err,
                  f"status {running.returncode}, left {os.listdir(unpack_dir)}: {err[-300:]}")

        # Archives that must not be unpacked, or loaded.
        bomb = os.path.join(tmp, "bomb.fmu")
        with zipfile.ZipFile(bomb, "w", compression=zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", FAULTY_DESCRIPTION)
            z.write(faulty_so, "binaries/linux64/faulty.so")
            z.writestr("resources/zeros.bin", bytes(64 << 20))  # 64 MB of zeros in a few KB
        check("the bomb is small", os.path.getsize(bomb) < (1 << 20), str(os.path.getsize(bomb)))
        refused = run("--fmu", bomb, "--simulate", "--output", simulated_csv, "--max-unpacked-mb", "16", env=quiet_env)
        check("an FMU that would unpack past --max-unpacked-mb is refused before anything is written",
              refused.returncode == 2 and "more than the 16 MB allowed" in refused.stderr and os.listdir(unpack_dir) == [],
              refused.stderr[-300:])
        described = run("--fmu", bomb, "--describe", "--max-unpacked-mb", "16", env=quiet_env)
        check("--describe reads modelDescription.xml alone, unpacking nothing",
              described.returncode == 0 and "fault_step" in described.stdout and os.listdir(unpack_dir) == [],
              described.stderr[-300:])
        outside = os.path.join(tmp, "outside.fmu")
        with zipfile.ZipFile(outside, "w") as z:
            z.writestr("modelDescription.xml", FAULTY_DESCRIPTION.replace('modelIdentifier="faulty"',
                                                                          'modelIdentifier="../../evil"'))
            z.write(faulty_so, "binaries/linux64/faulty.so")
        refused = run("--fmu", outside, "--simulate", "--output", simulated_csv)
        check("a modelIdentifier that is a path is refused, naming it",
              refused.returncode == 2 and "../../evil" in refused.stderr and "C syntax" in refused.stderr,
              refused.stderr[-300:])

        with tempfile.TemporaryDirectory() as state_dir:
            server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--state-dir",
                                       state_dir, "--log-level", "warn"], stdout=subprocess.PIPE, text=True)
            endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
            try:
                learned = run("--fmu", cooling_fmu, "--map", cooling_map, "--endpoint", endpoint, "--steps", "1536",
                              "--eval-episodes", "1", "--seed", "4", "--json", "--quiet")
                summary = json.loads(learned.stdout.strip().splitlines()[-1])["summary"] if learned.returncode == 0 else {}
                check("the cooling FMU trains a tc-hybrid session through the server",
                      summary.get("algo") == "tc-hybrid" and summary.get("session_env_steps") == 1536
                      and summary.get("updates", 0) > 0 and set(summary.get("eval_totals", {})) == {"energy", "cost", "violation"},
                      learned.stderr[-800:])

                valves_csv, valves_map = os.path.join(tmp, "valves.csv"), os.path.join(tmp, "valves.toml")
                with open(valves_csv, "w") as f:
                    f.write("time,valve_1,valve_2\n" + "".join(f"{k * 3600},{(k % 24) / 12 - 1},0.5\n" for k in range(24 * 4 + 1)))
                with open(valves_map, "w") as f:
                    f.write(valve_map("valves.csv"))
                planned = run("--fmu", cooling_fmu, "--map", valves_map, "--endpoint", endpoint, "--algo", "mpc",
                              "--steps", "192", "--eval-episodes", "1", "--seed", "4", "--json", "--quiet")
                summary = json.loads(planned.stdout.strip().splitlines()[-1])["summary"] if planned.returncode == 0 else {}
                config = session_config(bin_dir, endpoint, summary.get("session", ""))
                check("an mpc session through tcrl-fmu plans with the map's boundary inputs as its forecast and its [planner]'s band",
                      summary.get("algo") == "mpc" and summary.get("session_env_steps") == 192
                      and config.get("exogenous") == "1" and config.get("obs_scaling") == "none"
                      and config.get("comfort_bands") == "0,21,24,1",
                      f"{config} {planned.stderr[-800:]}")

                baseline = run("--fmu", cooling_fmu, "--map", cooling_map, "--baseline", "--seed", "4",
                               "--eval-episodes", "1", "--json", "--quiet")
                plant = subprocess.run([f"{bin_dir}/tcrl-cooling", "--baseline", "--seed", "4", "--eval-episodes", "1",
                                        "--json", "--quiet"], capture_output=True, text=True)
                day = [json.loads(out.stdout.strip().splitlines()[-1])["summary"]["eval_returns"][0]
                       if out.returncode == 0 else None for out in (baseline, plant)]
                check("--baseline runs the map's [incumbent], the cooling plant's simple baseline, to the same day",
                      day[0] is not None and day[0] == day[1], str(day) + baseline.stderr[-300:])
                guards = os.path.join(tmp, "guards.json")
                with open(guards, "w") as f:
                    json.dump({"safe_ranges": [{"obs": 0, "low": 19.0, "high": 23.0}], "fallback_hold_steps": 1}, f)
                guarded = run("--fmu", cooling_fmu, "--map", cooling_map, "--endpoint", endpoint, "--steps", "960",
                              "--guards", guards, "--shadow", "--eval-episodes", "0", "--json", "--quiet")
                s = json.loads(guarded.stdout.strip().splitlines()[-1])["summary"] if guarded.returncode == 0 else {}
                check("--shadow and --guards through tcrl-fmu: every step learned from the map's incumbent",
                      s.get("shadow") == "baseline" and s.get("applied_actions", {}).get("steps") == 960
                      and s.get("guards", {}).get("config", {}).get("fallback_hold_steps") == 1, guarded.stderr[-500:])
                no_incumbent = run("--fmu", faulty, "--map", healthy_map, "--endpoint", endpoint, "--shadow")
                check("--shadow on a map without [incumbent]: exit 2, says what to add",
                      no_incumbent.returncode == 2 and "[incumbent]" in no_incumbent.stderr, no_incumbent.stderr)

                crashed = run("--fmu", faulty, "--map", crashing_map, "--endpoint", endpoint, "--steps", "500",
                              "--eval-episodes", "0", "--quiet", env={**os.environ, "TMPDIR": unpack_dir})
                session = crashed.stderr.split("--session ")[-1].split()[0] if "--session " in crashed.stderr else ""
                check("an FMU that crashes ends the client with exit status 3 and says how to resume",
                      crashed.returncode == 3 and "crashed this process" in crashed.stderr and session, crashed.stderr[-800:])
                check("the crashed client leaves no unpacked FMU behind", os.listdir(unpack_dir) == [],
                      str(os.listdir(unpack_dir)))
                check("the server outlives the crash and keeps the session's steps",
                      server.poll() is None and session_env_steps(bin_dir, endpoint, session) == 29,
                      str(session_env_steps(bin_dir, endpoint, session)))
                resumed = run("--fmu", faulty, "--map", healthy_map, "--endpoint", endpoint, "--session", session,
                              "--steps", "100", "--eval-episodes", "0", "--quiet", "--json")
                check("a restarted client resumes the session", resumed.returncode == 0 and
                      session_env_steps(bin_dir, endpoint, session) == 129, resumed.stderr[-800:])
            finally:
                server.send_signal(signal.SIGTERM)
                server.wait(timeout=20)
    if failures:
        print(f"{len(failures)} check(s) failed")
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
