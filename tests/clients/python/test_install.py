"""`pip install ./clients/python` works offline: the package's in-tree build backend needs
nothing from PyPI, and the Debian packages satisfy its dependencies. A copy of
clients/python alone installs too, and the package's version is the project's."""
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
PACKAGE = os.path.join(ROOT, "clients", "python")


def project_version():
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        return re.search(r"project\(tcrl VERSION ([0-9.]+)", f.read()).group(1)


def pip_install(venv, *args):
    # --no-index: any download attempt would fail the install
    return subprocess.run([os.path.join(venv, "bin", "pip"), "install", "--no-index", "--no-cache-dir", *args],
                          capture_output=True, text=True, timeout=300)


def imported_from(venv, cwd):
    script = "import tcrl; print(tcrl.__file__, tcrl.__version__)"
    shown = subprocess.run([os.path.join(venv, "bin", "python"), "-c", script], capture_output=True, text=True,
                           cwd=cwd, env={"PATH": os.environ["PATH"]})
    assert shown.returncode == 0, shown.stderr
    return shown.stdout.split()


def test_pip_installs_a_wheel_and_an_editable_checkout(tmp_path):
    venv = str(tmp_path / "venv")
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv], check=True)
    installed = pip_install(venv, PACKAGE)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    path, version = imported_from(venv, str(tmp_path))
    assert path.startswith(venv) and version == project_version()
    shown = subprocess.run([os.path.join(venv, "bin", "pip"), "show", "tcrl"], capture_output=True, text=True)
    assert "Requires: msgpack, numpy, pyzmq" in shown.stdout
    command = subprocess.run([os.path.join(venv, "bin", "tcrl"), "--help"], capture_output=True, text=True)
    assert command.returncode == 0 and "hello" in command.stdout
    editable = pip_install(venv, "--force-reinstall", "--no-deps", "-e", PACKAGE)
    assert editable.returncode == 0, editable.stdout + editable.stderr
    path, version = imported_from(venv, str(tmp_path))
    assert path == os.path.join(PACKAGE, "tcrl", "__init__.py") and version == project_version()


def test_the_package_version_is_the_projects():
    with open(os.path.join(PACKAGE, "tcrl", "_version.py"), encoding="utf-8") as f:
        assert re.search(r'VERSION = "([0-9.]+)"', f.read()).group(1) == project_version()


def test_a_copy_of_the_package_folder_alone_installs(tmp_path):
    copy = tmp_path / "python"  # what a simulator machine gets: no CMakeLists.txt above it
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    venv = str(tmp_path / "venv")
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv], check=True)
    installed = pip_install(venv, str(copy))
    assert installed.returncode == 0, installed.stdout + installed.stderr
    path, version = imported_from(venv, str(tmp_path))
    assert path.startswith(venv) and version == project_version()
