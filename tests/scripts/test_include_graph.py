"""scripts/include_graph.py finds a cycle between two rooms (a .cpp including the header of
a room whose header includes its own), and passes a tree without one."""
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "include_graph.py"


def write(top, files):
    for name, text in files.items():
        path = top / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def check(top, folder):
    return subprocess.run([sys.executable, str(SCRIPT), "--top", str(top), "--check", folder],
                          capture_output=True, text=True)


def test_a_back_arrow_between_two_rooms_is_a_cycle(tmp_path):
    write(tmp_path, {"server/service/session.h": '#include "service/streams.h"\n',
                     "server/service/session.cpp": '#include "service/session.h"\n',
                     "server/service/streams.h": "#include <map>\n",
                     "server/service/streams.cpp": '#include "service/streams.h"\n#include "service/session.h"\n'})
    result = check(tmp_path, "server/service")
    assert result.returncode == 1
    assert "cycle: server/service/session <-> server/service/streams" in result.stdout


def test_a_tree_without_cycles_passes_and_counts_its_rooms(tmp_path):
    write(tmp_path, {"server/service/session.h": '#include "service/streams.h"\n',
                     "server/service/session.cpp": '#include "service/session.h"\n#include "proto/value.h"\n',
                     "server/service/streams.h": "#include <map>\n",
                     "server/service/streams.cpp": '#include "service/streams.h"\n',
                     "proto/value.h": "\n"})
    result = check(tmp_path, "server/service")
    assert result.returncode == 0, result.stdout
    assert result.stdout.startswith("2 rooms, 1 arrows, 0 cycles")  # proto is outside the folder measured
