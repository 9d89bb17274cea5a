"""The docker/ files, checked without a Docker engine: compose.yaml, the Prometheus config
and the Grafana provisioning parse and agree with each other, every series the dashboard
queries is one a live tcrl-server exports, and the Dockerfile's runtime stage installs a
package for every shared library the executables load.

TCRL_BIN_DIR names the folder of the executables (ctest sets it; default build/bin)."""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.request

import pytest
import yaml

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DOCKER = os.path.join(REPO, "docker")
BIN_DIR = os.environ.get("TCRL_BIN_DIR", os.path.join(REPO, "build", "bin"))
sys.path.insert(0, os.path.join(REPO, "clients", "python"))
import tcrl  # noqa: E402


def load_yaml(*path):
    with open(os.path.join(DOCKER, *path), encoding="utf-8") as f:
        return yaml.safe_load(f)


def flag(command, name):
    return command[command.index(name) + 1]


@pytest.fixture(scope="module")
def compose():
    return load_yaml("compose.yaml")


def test_prometheus_scrapes_the_port_the_server_serves_metrics_on(compose):
    server = compose["services"]["server"]["command"]
    metrics_port = flag(server, "--metrics-endpoint").rsplit(":", 1)[1]
    targets = [t for job in load_yaml("prometheus.yml")["scrape_configs"] for c in job["static_configs"]
               for t in c["targets"]]
    assert targets == [f"server:{metrics_port}"]
    prometheus = compose["services"]["prometheus"]
    assert "./prometheus.yml:/etc/prometheus/prometheus.yml:ro" in prometheus["volumes"]
    promtool = shutil.which("promtool")
    if promtool:  # Debian's prometheus package has it
        checked = subprocess.run([promtool, "check", "config", os.path.join(DOCKER, "prometheus.yml")],
                                 capture_output=True, text=True)
        assert checked.returncode == 0, checked.stdout + checked.stderr


def test_grafana_loads_the_dashboard_from_the_prometheus_data_source(compose):
    grafana = compose["services"]["grafana"]
    for volume in grafana["volumes"]:
        source = volume.split(":", 1)[0]
        assert os.path.isdir(os.path.join(DOCKER, source)), volume
    source = load_yaml("grafana", "provisioning", "datasources", "prometheus.yaml")["datasources"][0]
    assert source["url"] == "http://prometheus:9090" and source["uid"] == "prometheus"
    provider = load_yaml("grafana", "provisioning", "dashboards", "tcrl.yaml")["providers"][0]
    assert provider["options"]["path"] == "/var/lib/grafana/dashboards"
    home = grafana["environment"]["GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH"]
    assert os.path.isfile(os.path.join(DOCKER, "grafana", "dashboards", os.path.basename(home)))
    dashboard = dashboard_json()
    assert dashboard["uid"] == "tcrl"
    for panel in dashboard["panels"]:
        assert panel["datasource"]["uid"] == source["uid"], panel["title"]


def test_every_client_service_has_the_keys_the_curve_server_needs(compose):
    services = compose["services"]
    assert "--curve-secret-key" in services["server"]["command"]
    for name, service in services.items():
        text = json.dumps(service)
        if "tcp://server:5555" in text and "python" not in name:
            assert "--server-key" in text and "--client-key" in text, name
        if "tcp://server:5555" in text:
            assert service["environment"]["TCRL_CLIENT_KEY"].endswith(".key_secret"), name


def dashboard_json():
    with open(os.path.join(DOCKER, "grafana", "dashboards", "tcrl.json"), encoding="utf-8") as f:
        return json.load(f)


def exported_names():
    """The metric names a server with one trained, checkpointed session exports."""
    with tempfile.TemporaryDirectory() as state:
        server = subprocess.Popen([os.path.join(BIN_DIR, "tcrl-server"), "--endpoint", "tcp://127.0.0.1:*",
                                   "--log-level", "warn", "--learner", "sync", "--state-dir", state,
                                   "--metrics-endpoint", "127.0.0.1:0"], stdout=subprocess.PIPE, text=True)
        try:
            endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
            url = server.stdout.readline().strip().rsplit(" ", 1)[-1]
            with tcrl.Client(endpoint) as client:
                session = client.create_session(algo="dqn", obs_dim=2, action={"n": 2})
                session.step([0.0, 0.0], reset=True)
                session.step([0.1, 0.0], reward=1.0, terminated=True)
                session.save()
            with urllib.request.urlopen(url, timeout=10) as response:
                text = response.read().decode()
        finally:
            server.terminate()
            server.wait(timeout=20)
    names = set()
    for line in text.splitlines():
        if line and not line.startswith("#"):
            name = re.split(r"[{ ]", line, maxsplit=1)[0]
            names.add(re.sub(r"_(bucket|sum|count)$", "", name))
            names.add(name)
    return names


def test_every_series_the_dashboard_queries_is_exported():
    queried = set()
    for panel in dashboard_json()["panels"]:
        for target in panel["targets"]:
            queried |= set(re.findall(r"\b((?:tcrl|process)_[a-z0-9_]+)\b", target["expr"]))
    queried |= set(re.findall(r"\b(tcrl_[a-z0-9_]+)\b", json.dumps(dashboard_json()["templating"])))
    exported = exported_names()
    assert queried and queried <= exported, sorted(queried - exported)


def runtime_packages():
    """The packages the Dockerfile's runtime stage installs with apt-get."""
    with open(os.path.join(DOCKER, "Dockerfile"), encoding="utf-8") as f:
        text = f.read()
    runtime = text[text.rindex("FROM "):]
    install = re.search(r"apt-get install ([^&]*)&&", runtime, re.S).group(1)
    return {word for word in install.replace("\\", " ").split() if not word.startswith("-")}


def closure(packages):
    """The packages and everything they depend on (apt's view of this machine's archive)."""
    listed = subprocess.run(["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests",
                             "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances", *sorted(packages)],
                            capture_output=True, text=True, check=True).stdout
    names = set(packages)
    for line in listed.splitlines():
        word = line.strip().split()[-1] if line.strip() else ""
        if word and not word.startswith("<"):
            names.add(word.split(":")[0])
    return names


@pytest.mark.skipif(shutil.which("ldd") is None or shutil.which("apt-cache") is None or shutil.which("dpkg") is None,
                    reason="needs ldd, dpkg and apt-cache")
def test_the_runtime_image_has_every_shared_library_the_executables_and_the_fmu_load():
    """No engine runs the image here, so this checks what it can: every shared library an
    executable in build/bin (and the bundled FMUs' binaries) loads comes from a package the
    runtime stage installs, one of their dependencies, or a package every Debian image has."""
    have = closure(runtime_packages())
    binaries = [os.path.join(BIN_DIR, name) for name in os.listdir(BIN_DIR)
                if name.startswith("tcrl") and not name.startswith("tcrl-bench")]
    for model in ("cooling_plant", "zone_heat_pump"):
        fmu_binary = os.path.join(os.path.dirname(BIN_DIR), "fmu", model, "binaries", "linux64", model + ".so")
        if os.path.exists(fmu_binary):
            binaries.append(fmu_binary)
    needed = {}  # library path -> the binaries that load it
    for binary in binaries:
        linked = subprocess.run(["ldd", binary], capture_output=True, text=True).stdout
        for path in re.findall(r"=> (/\S+)", linked):
            needed.setdefault(os.path.realpath(path), set()).add(os.path.basename(binary))
    owners = {}  # library path -> package
    searched = subprocess.run(["dpkg", "-S", *sorted(needed)], capture_output=True, text=True).stdout
    for line in searched.splitlines():
        package, _, path = line.partition(": ")
        owners[path.strip()] = package.split(":")[0]
    priorities = dict(line.split(" ", 1) for line in subprocess.run(
        ["dpkg-query", "-W", "-f=${Package} ${Priority}\n", *sorted(set(owners.values()))],
        capture_output=True, text=True).stdout.splitlines() if " " in line)
    missing = {}
    for path, users in needed.items():
        package = owners.get(path)
        if package is None:
            continue  # not from a package (/usr/lib/x86_64-linux-gnu symlinks are resolved above)
        if package not in have and priorities.get(package) != "required":
            missing.setdefault(package, set()).update(users)
    assert not missing, f"the runtime stage lacks packages the executables need: {missing}"
