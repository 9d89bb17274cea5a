"""The PEP 517 build backend of the tcrl package, using only the standard library.

pip builds a package in an isolated environment into which it downloads the backend
named in pyproject.toml (setuptools, flit...). PyPI is out of reach where tcrl runs, so
this backend lives in the source tree and needs nothing: ``pip install ./clients/python``
then works offline. It builds a pure-Python wheel of the ``tcrl`` folder, and an editable
wheel (``pip install -e``) that points a .pth file at this checkout. The metadata comes
from pyproject.toml's [project] table (console scripts from [project.scripts]); the
version from tcrl/_version.py. It reads nothing outside clients/python, so a copy of that
folder alone (what a simulator machine gets) installs.
"""
import base64
import hashlib
import os
import re
import zipfile

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    raise SystemExit("building the tcrl package needs Python 3.11 or later (for tomllib); "
                     "with an older Python, put clients/python on PYTHONPATH instead of installing") from None

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = "tcrl"


def _project():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        project = tomllib.load(f)["project"]
    with open(os.path.join(ROOT, PACKAGE, "_version.py"), encoding="utf-8") as f:
        project["version"] = re.search(r'VERSION = "([0-9.]+)"', f.read()).group(1)
    return project


def _metadata(project):
    lines = ["Metadata-Version: 2.1", f"Name: {project['name']}", f"Version: {project['version']}",
             f"Summary: {project['description']}", f"Requires-Python: {project['requires-python']}"]
    lines += [f"Requires-Dist: {d}" for d in project.get("dependencies", [])]
    with open(os.path.join(ROOT, project["readme"]), encoding="utf-8") as f:
        readme = f.read()
    return "\n".join(lines + ["Description-Content-Type: text/markdown", "", readme])


def _record_line(name, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def _write_wheel(wheel_directory, files):
    """Writes files ({archive name: bytes}) plus the dist-info into a py3-none-any wheel."""
    project = _project()
    dist = f"{project['name']}-{project['version']}"
    info = f"{dist}.dist-info"
    files = dict(files)
    files[f"{info}/METADATA"] = _metadata(project).encode()
    files[f"{info}/WHEEL"] = b"Wheel-Version: 1.0\nGenerator: tcrl_build\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
    files[f"{info}/top_level.txt"] = f"{PACKAGE}\n".encode()
    scripts = project.get("scripts", {})
    if scripts:
        lines = ["[console_scripts]"] + [f"{name} = {target}" for name, target in scripts.items()]
        files[f"{info}/entry_points.txt"] = ("\n".join(lines) + "\n").encode()
    record = [_record_line(name, data) for name, data in files.items()] + [f"{info}/RECORD,,"]
    files[f"{info}/RECORD"] = ("\n".join(record) + "\n").encode()
    wheel_name = f"{dist}-py3-none-any.whl"
    with zipfile.ZipFile(os.path.join(wheel_directory, wheel_name), "w", zipfile.ZIP_DEFLATED) as wheel:
        for name, data in files.items():
            wheel.writestr(name, data)
    return wheel_name


def _package_files():
    files = {}
    for folder, _, names in os.walk(os.path.join(ROOT, PACKAGE)):
        for name in sorted(names):
            if name.endswith(".py") or name == "py.typed":
                path = os.path.join(folder, name)
                with open(path, "rb") as f:
                    files[os.path.relpath(path, ROOT).replace(os.sep, "/")] = f.read()
    return files


def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_editable(config_settings=None):
    return []


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    return _write_wheel(wheel_directory, _package_files())


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    return _write_wheel(wheel_directory, {f"_{PACKAGE}_editable.pth": (ROOT + "\n").encode()})
