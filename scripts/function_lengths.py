#!/usr/bin/python3
"""The longest C++ functions of the given folders, and a check of their limit.

A function is a definition whose body opens at the end of a line at namespace level (column 0 in
the project's clang-format layout) or inside a class, and closes at the matching brace; its
length counts the lines from its signature's first line to the closing brace. Lambdas and
nested blocks count towards the function that holds them.

Usage: scripts/function_lengths.py [--max N] [--most K] [--limit NAME=N ...] DIR...
Prints the K longest (default 10); exit 1 when one is over --max (or its own --limit), 2 for
bad usage.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

# The first line of a definition at namespace level or in a class body (not a control
# statement, not a namespace, class, struct, enum or an initializer list).
SIGNATURE = re.compile(r"^(?:  )?[A-Za-z_~][\w:<>,*&\s~\[\]]*\b(~?[\w:]+|operator\S+)\s*\(")
NOT_FUNCTION = re.compile(r"^\s*(?:if|for|while|switch|return|namespace|class|struct|enum|union|"
                          r"using|typedef|template\s*<[^>]*>\s*(?:class|struct))\b")


def strip_literals(line: str) -> str:
    """The line without string and char literals and // comments (braces in them don't count)."""
    line = re.sub(r'"(?:\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(?:\\.|[^'\\])*'", "''", line)
    return line.split("//", 1)[0]


def functions(path: Path) -> list[tuple[int, str, int]]:
    """(length, name, first line) of each function defined in the file."""
    lines = path.read_text(errors="replace").splitlines()
    out = []
    depth = 0
    start = None  # (line index, name, depth at its signature)
    pending = None  # a signature seen, its body not yet open
    in_block_comment = False
    for i, raw in enumerate(lines):
        line = raw
        if in_block_comment:
            if "*/" not in line:
                continue
            line = line.split("*/", 1)[1]
            in_block_comment = False
        if "/*" in line and "*/" not in line.split("/*", 1)[1]:
            line = line.split("/*", 1)[0]
            in_block_comment = True
        code = strip_literals(line)
        if start is None and pending is None and depth <= 2:
            m = SIGNATURE.match(code)
            if m and not NOT_FUNCTION.match(code) and not code.rstrip().endswith(";"):
                pending = (i, m.group(1), depth)
        for ch in code:
            if ch == "{":
                if pending is not None and start is None:
                    start = pending
                    pending = None
                depth += 1
            elif ch == "}":
                depth -= 1
                if start is not None and depth == start[2]:
                    out.append((i - start[0] + 1, start[1], start[0] + 1))
                    start = None
        if pending is not None and code.rstrip().endswith(";") and start is None:
            pending = None  # a declaration
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--max", type=int, default=0, help="the limit (0: none)")
    parser.add_argument("--most", type=int, default=10, help="how many to print")
    parser.add_argument("--limit", action="append", default=[],
                        help="NAME=N: a stricter limit for the functions of that unqualified name (e.g. Solve=80)")
    args = parser.parse_args()
    limits = {}
    for item in args.limit:
        name, _, value = item.partition("=")
        if not value.isdigit():
            print(f"function_lengths.py: --limit {item}: expected NAME=N", file=sys.stderr)
            return 2
        limits[name] = int(value)
    found = []
    for folder in args.folders:
        if not folder.is_dir():
            print(f"function_lengths.py: {folder} is not a folder", file=sys.stderr)
            return 2
        for path in sorted(folder.rglob("*.cc")) + sorted(folder.rglob("*.h")):
            found += [(n, name, f"{path}:{line}") for n, name, line in functions(path)]
    found.sort(key=lambda f: -f[0])
    for n, name, where in found[:args.most]:
        print(f"{n:5d}  {name}  {where}")
    status = 0
    for n, name, where in found:
        limit = limits.get(name, args.max)
        if limit and n > limit:
            print(f"function_lengths.py: {name} ({where}) has {n} lines, more than {limit}",
                  file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
