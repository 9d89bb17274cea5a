#!/usr/bin/python3
"""Measures the include graph of tcrl's C++ sources, as the architecture reviews do.

A room is a .h and its .cpp counted as one. An arrow runs from a room to each room whose
header one of its files includes. A cycle among rooms is a back-arrow: it need not be a
compile cycle (a .cpp may include a header that includes its own), but it means two rooms
each know the other.

    scripts/include_graph.py [FOLDER ...]    rooms, arrows, cycles, largest rooms
    scripts/include_graph.py --check FOLDER  exit 1 if FOLDER's rooms have a cycle

FOLDERs are paths from the repository's top (--top, default this repository), e.g.
server/service (default: server).
"""
import argparse
import re
import sys
from pathlib import Path

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def room_of(path, top):
    """The room a source file belongs to: its path from the top, without the extension."""
    return str(path.relative_to(top).with_suffix(""))


def resolve(include, including_file, top):
    # Where an include "a/b.h" is looked up, in order (the targets' include directories).
    for root in [including_file.parent, top / "server", top]:
        candidate = (root / include).resolve()
        if candidate.is_file():
            return candidate
    return None  # a system or generated header


def graph(folders, top):
    """{room: set of rooms it includes}, and {room: lines}, for the rooms under folders."""
    files = [f for folder in folders for f in sorted((top / folder).rglob("*")) if f.suffix in (".h", ".cpp")]
    arrows, lines = {}, {}
    inside = {room_of(f, top) for f in files}
    for f in files:
        room = room_of(f, top)
        text = f.read_text()
        lines[room] = lines.get(room, 0) + text.count("\n")
        targets = arrows.setdefault(room, set())
        for include in INCLUDE.findall(text):
            target = resolve(include, f, top)
            if target is None or top not in target.parents:
                continue
            target_room = room_of(target, top)
            if target_room != room and target_room in inside:
                targets.add(target_room)
    return arrows, lines


def cycles(arrows):
    """The strongly connected components with more than one room (Tarjan's algorithm)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(arrows.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in sorted(arrows):
        if v not in index:
            visit(v)
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="*", default=["server"])
    parser.add_argument("--check", action="store_true", help="exit 1 when the rooms have a cycle")
    parser.add_argument("--largest", type=int, default=5, help="how many of the largest rooms to list")
    parser.add_argument("--top", type=Path, default=Path(__file__).resolve().parent.parent,
                        help="the repository's top folder")
    args = parser.parse_args()
    top = args.top.resolve()
    for folder in args.folders:
        if not (top / folder).is_dir():
            parser.error(f"{folder} is not a folder under {top}")
    arrows, lines = graph(args.folders, top)
    found = cycles(arrows)
    print(f"{len(arrows)} rooms, {sum(len(t) for t in arrows.values())} arrows, {len(found)} cycles")
    for component in found:
        print("  cycle: " + " <-> ".join(component))
    for room, n in sorted(lines.items(), key=lambda kv: -kv[1])[: args.largest]:
        print(f"  {n:5d} lines  {room}")
    if args.check and found:
        sys.exit(1)


if __name__ == "__main__":
    main()
