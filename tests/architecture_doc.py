#!/usr/bin/env python3
"""Checks docs/architecture.md's edge list against the build's own links.

    python3 tests/architecture_doc.py BUILD/architecture-links.txt docs/architecture.md

The links file is written when the build is configured (cmake/Layers.cmake, evovox_write_links):
"target -> linked public|private" per line. The page lists, per target, its public links and then,
in parentheses, those it links privately ("(geometry privately)"); the command's links are all
private. Every target, every link and its kind must agree; exit 1 with the differences otherwise.
"""
import re
import sys


def short(name):
    return "evovox" if name == "evovox" else name.removeprefix("evovox_")


def build_links(path):
    links = {}
    for line in open(path, encoding="utf-8"):
        line = line.strip()
        if not line:
            continue
        m = re.fullmatch(r"(\S+) -> (\S+) (public|private)", line)
        if not m:
            sys.exit(f"{path}: unreadable line {line!r}")
        links.setdefault(short(m.group(1)), set()).add((short(m.group(2)), m.group(3)))
    return links


def documented_links(path, targets):
    links = {}
    for line in open(path, encoding="utf-8"):
        m = re.fullmatch(r"    (evovox\S*) -> ([^(]*?)\s*(?:\((.*) privately\))?\s*", line.rstrip("\n"))
        if not m:
            continue
        source = short(m.group(1))
        kind = "private" if source == "evovox" else "public"
        named = {(n.strip(), kind) for n in m.group(2).split(",") if n.strip()}
        if m.group(3):
            # Only evovox targets; the parentheses also name external packages (cpp-httplib).
            named |= {(n.strip(), "private") for n in m.group(3).split(",") if n.strip() in targets}
        links[source] = named
    return links


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    built = build_links(sys.argv[1])
    targets = set(built) | {name for edges in built.values() for name, _ in edges}
    documented = documented_links(sys.argv[2], targets)
    problems = []
    for source in sorted(set(built) | set(documented)):
        have, said = built.get(source, set()), documented.get(source, set())
        for name, kind in sorted(have - said):
            problems.append(f"{source} links {name} ({kind}); the page does not say so")
        for name, kind in sorted(said - have):
            problems.append(f"the page says {source} links {name} ({kind}); the build does not")
    if problems:
        print(f"{sys.argv[2]}: the edge list differs from the build's links (bash scripts/architecture-graph.sh prints them):")
        print("\n".join("  " + p for p in problems))
        return 1
    print(f"{sys.argv[2]}: {sum(len(e) for e in built.values())} links of {len(built)} targets, as built")
    return 0


if __name__ == "__main__":
    sys.exit(main())
