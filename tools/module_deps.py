#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Module dependencies of libsmplcap as its #includes have them.

Scans libsmplcap/include/smplcap/<module>/ and libsmplcap/src/<module>/ for `#include "smplcap/<other>/..."`
and prints a markdown table (module, depends on, through which files) and a Mermaid graph, for
docs/architecture.md. Usage: /usr/bin/python3 tools/module_deps.py [--check|--write docs/architecture.md]
(--check exits 1 when the generated block in that file is out of date; --write replaces it; ctest
runs --check).
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIB = ROOT / "libsmplcap"
INCLUDE = re.compile(r'^\s*#\s*include\s+[<"]smplcap/(\w+)/([\w./]+)[>"]', re.M)
BEGIN, END = "<!-- module-deps:begin (tools/module_deps.py) -->", "<!-- module-deps:end -->"


def scan():
    deps = {}  # module -> {dep: set(files)}
    for base in (LIB / "include" / "smplcap", LIB / "src"):
        for mod_dir in sorted(p for p in base.iterdir() if p.is_dir()):
            mod = mod_dir.name
            deps.setdefault(mod, {})
            for f in sorted(mod_dir.rglob("*")):
                if f.suffix not in (".h", ".cpp", ".in"):
                    continue
                for other, _ in INCLUDE.findall(f.read_text(encoding="utf-8")):
                    if other != mod:
                        deps[mod].setdefault(other, set()).add(str(f.relative_to(LIB)))
    return deps


def render(deps):
    lines = [BEGIN, "", "| module | depends on (from #includes) |", "|---|---|"]
    for mod in sorted(deps):
        lines.append(f"| {mod} | {', '.join(sorted(deps[mod])) or '—'} |")
    lines += ["", "```mermaid", "graph LR"]
    for mod in sorted(deps):
        for d in sorted(deps[mod]):
            lines.append(f"  {mod} --> {d}")
    lines += ["```", "", END]
    return "\n".join(lines)


def main():
    text = render(scan())
    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        doc = pathlib.Path(sys.argv[2]).read_text(encoding="utf-8")
        i, j = doc.find(BEGIN), doc.find(END)
        current = doc[i:j + len(END)] if i >= 0 and j >= 0 else ""
        if current != text:
            print(f"{sys.argv[2]}: module dependency block is out of date; run tools/module_deps.py", file=sys.stderr)
            return 1
        return 0
    if len(sys.argv) == 3 and sys.argv[1] == "--write":
        path = pathlib.Path(sys.argv[2])
        doc = path.read_text(encoding="utf-8")
        i, j = doc.find(BEGIN), doc.find(END)
        if i < 0 or j < 0:
            print(f"{path}: no '{BEGIN}' ... '{END}' block to replace", file=sys.stderr)
            return 1
        path.write_text(doc[:i] + text + doc[j + len(END):], encoding="utf-8")
        return 0
    if "--files" in sys.argv:
        for mod, ds in sorted(scan().items()):
            for d, files in sorted(ds.items()):
                print(f"{mod} -> {d}: {', '.join(sorted(files))}")
        return 0
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
