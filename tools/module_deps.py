#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Module dependencies of libsmplcap as its #includes have them, checked against the allowed edges.

Scans libsmplcap/include/smplcap/<module>/ and libsmplcap/src/<module>/ for #include lines and
resolves each as the compiler does (the including file's folder, then the library's include dirs
include/ and src/). `smplcap/<other>/...` is an edge to <other>; a header under src/<other>/ is an
edge to <other> AND an include of <other>'s PRIVATE header. tools/module_edges.txt lists what is
allowed (`a -> b`, `a -> b/private.h`, `a -> *` for a top module nothing may depend on; every line
with a reason).

Usage: /usr/bin/python3 tools/module_deps.py [--root DIR] [--edges FILE] MODE
  (no mode)        print the generated markdown block (table, Mermaid graph, notes)
  --check [DOC]    exit 1 on an edge or private include the allowed list lacks, a public header
                   that includes a private one, an edge into a top module, a cycle in the allowed
                   list, a joint table outside body, an Options default repeated in apps/ (the two
                   pattern checks below); and, when DOC is given, when DOC's generated block is out
                   of date (ctest module_deps_current runs --check docs/architecture.md)
  --write DOC      the same rules, then replaces DOC's block (refuses while a rule fails)
  --files          every edge and the files behind it; allowed edges no include uses

Pattern checks (text patterns, not a parser; docs/architecture.md "Rooms"):
  joint tables     body/joint_sets.h is the one room for joint tables. In libsmplcap outside
                   include/smplcap/body and src/body, in apps/ and in python/src, a braced list of
                   JOINT_TABLE_MIN (10) or more integers, all within [-1, JOINT_INDEX_MAX] (30), reads
                   as a joint table (a joint map, parents, a flip permutation, an index array) and
                   fails. A list that is not one says so on its line or the line above:
                   `// module-deps: not a joint table (why)`.
  option defaults  a default lives once, in its C++ Options struct (TORCH_ARG(type, name) = value in
                   libsmplcap/include). In apps/*.cpp, the help text of an add_option/add_flag whose
                   name (--max-frames -> max_frames) is such a field fails when it spells that
                   field's numeric default as "(N)", "(default N)" or "default N": bind the field and
                   let CLI11 show its value (->capture_default_str()).
"""
import argparse
import pathlib
import re
import sys

TOOLS = pathlib.Path(__file__).resolve().parent
INCLUDE = re.compile(r'^\s*#\s*include\s+([<"])([^>"]+)[>"]', re.M)
BEGIN, END = "<!-- module-deps:begin (tools/module_deps.py) -->", "<!-- module-deps:end -->"
EDGE = re.compile(r'^(\w+)\s*->\s*(\*|\w+(?:/[\w./]+)?)\s*(?:#\s*(.*))?$')
LAYERING = re.compile(r'^\[layering: (kept|to remove)\]\s*')
SUFFIXES = (".h", ".hpp", ".cpp", ".in")
JOINT_LIST = re.compile(r"\{([-\d\s,]+)\}")
JOINT_TABLE_MIN, JOINT_INDEX_MAX = 10, 30
NOT_A_TABLE = "module-deps: not a joint table"
OPTION_DEFAULT = re.compile(r"TORCH_ARG\(\s*[^,]+?\s*,\s*(\w+)\s*\)\s*=\s*([^;{}]+);")
CLI_OPTION = re.compile(r'add_(?:option|flag)\(\s*"(--[\w-]+)[^"]*"\s*,\s*[^,"]+,\s*((?:"(?:[^"\\]|\\.)*"\s*)+)')
HELP_DEFAULT = re.compile(r"\((?:default:?\s*)?([-+]?\d[\d.eE+-]*)\)|default:?\s+([-+]?\d[\d.eE+-]*)")


class Allowed:
    """tools/module_edges.txt: module edges, private-header includes, top modules; reasons."""

    def __init__(self, path):
        self.path = path
        self.edges = {}    # (a, b) -> reason
        self.private = {}  # (a, "b/file.h") -> reason
        self.top = {}      # a -> reason (a -> *)
        self.errors = []
        for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            m = EDGE.match(line)
            where = f"{path.name}:{n}"
            if not m:
                self.errors.append(f"{where}: cannot read '{line}' (expected 'a -> b  # reason')")
                continue
            a, b, reason = m.group(1), m.group(2), (m.group(3) or "").strip()
            if not reason:
                self.errors.append(f"{where}: '{a} -> {b}' has no reason ('# why')")
            table = self.top if b == "*" else self.private if "/" in b else self.edges
            key = a if b == "*" else (a, b)
            if key in table:
                self.errors.append(f"{where}: '{a} -> {b}' is listed twice")
            table[key] = reason
        for a, f in self.private:
            if (a, f.split("/")[0]) not in self.edges:
                self.errors.append(f"{path.name}: '{a} -> {f}' needs the module edge "
                                   f"'{a} -> {f.split('/')[0]}' too")
        for (a, b) in list(self.edges) + [(a, f.split("/")[0]) for a, f in self.private]:
            if b in self.top:
                self.errors.append(f"{path.name}: '{a} -> {b}': {b} is a top module ({b} -> *), nothing may depend on it")
        cycle = self._cycle()
        if cycle:
            self.errors.append(f"{path.name}: the allowed edges have a cycle: {' -> '.join(cycle)}")

    def allows(self, a, b):
        return b not in self.top and (a in self.top or (a, b) in self.edges)

    def _cycle(self):
        graph = {}
        for a, b in self.edges:
            graph.setdefault(a, set()).add(b)
        state = {}

        def visit(node, stack):
            state[node] = 1
            for nxt in sorted(graph.get(node, ())):
                if state.get(nxt) == 1:
                    return stack[stack.index(nxt):] + [nxt] if nxt in stack else [node, nxt]
                if nxt not in state:
                    found = visit(nxt, stack + [nxt])
                    if found:
                        return found
            state[node] = 2
            return None

        for node in sorted(graph):
            if node not in state:
                found = visit(node, [node])
                if found:
                    return found
        return None

    def layering(self):
        """[(edge, kept|to remove, reason)] for the edges marked against the layering."""
        out = []
        for (a, b), reason in sorted({**self.edges, **self.private}.items()):
            m = LAYERING.match(reason)
            if m:
                out.append((f"{a} → {b}", m.group(1), reason[m.end():]))
        return out


def resolve(lib, src_file, quote, name):
    """The file an #include names, searched as GCC does with the library's include dirs
    (include/, then src/; the including file's folder first for "..."), or None."""
    dirs = ([src_file.parent] if quote == '"' else []) + [lib / "include", lib / "src"]
    for d in dirs:
        p = (d / name).resolve()
        if p.is_file():
            return p
    return None


def scan(lib):
    """deps: module -> {dep: set(files)}; private: [(module, file, header)] for includes of another
    module's private header; leaks: [(file, header)] for public headers that include a private one."""
    deps, private, leaks = {}, [], []
    inc, src = (lib / "include" / "smplcap").resolve(), (lib / "src").resolve()
    for base in (inc, src):
        if not base.is_dir():
            continue
        for mod_dir in sorted(p for p in base.iterdir() if p.is_dir()):
            mod = mod_dir.name
            deps.setdefault(mod, {})
            for f in sorted(mod_dir.rglob("*")):
                if f.suffix not in SUFFIXES or not f.is_file():
                    continue
                rel = str(f.relative_to(lib.resolve()))
                for quote, name in INCLUDE.findall(f.read_text(encoding="utf-8")):
                    target = resolve(lib.resolve(), f, quote, name)
                    if target is None:
                        # Not in the tree: a system header, or one generated into the build folder
                        # (smplcap/core/version_config.h).
                        m = re.match(r"smplcap/(\w+)/", name)
                        other = m.group(1) if m else None
                    elif target.is_relative_to(inc):
                        other = target.relative_to(inc).parts[0]
                    elif target.is_relative_to(src):
                        parts = target.relative_to(src).parts
                        other = parts[0] if len(parts) > 1 else None  # src/pch.h: no module
                        if base == inc:
                            leaks.append((rel, str(target.relative_to(lib.resolve()))))
                        if other is not None and other != mod:
                            private.append((mod, rel, "/".join(parts)))
                    else:
                        other = None
                    if other is not None and other != mod:
                        deps[mod].setdefault(other, set()).add(rel)
    return deps, private, leaks


def violations(deps, private, leaks, allowed):
    msgs = list(allowed.errors)
    for mod in sorted(deps):
        for dep, files in sorted(deps[mod].items()):
            if dep in allowed.top:
                msgs.append(f"new edge {mod} -> {dep}: {dep} is a top module, nothing may depend on it "
                            f"(included from {', '.join(sorted(files))})")
            elif not allowed.allows(mod, dep):
                msgs.append(f"new edge {mod} -> {dep}, not in {allowed.path.name} "
                            f"(included from {', '.join(sorted(files))})")
    for mod, f, header in sorted(set(private)):
        if (mod, header) not in allowed.private:
            msgs.append(f"private header: {f} includes {header}, a private header of "
                        f"{header.split('/')[0]} (allow it in {allowed.path.name} as "
                        f"'{mod} -> {header}  # reason', or make it public)")
    for f, header in sorted(set(leaks)):
        msgs.append(f"public header {f} includes the private header {header}")
    return msgs


def _sources(folder):
    return sorted(f for f in folder.rglob("*") if f.suffix in SUFFIXES and f.is_file()) if folder.is_dir() else []


def joint_tables(root):
    """A message per braced integer list outside body that reads as a joint table (see the docstring)."""
    lib = root / "libsmplcap"
    files = [f for base in (lib / "include" / "smplcap", lib / "src") for f in _sources(base)
             if f.relative_to(base).parts[0] != "body"]
    files += _sources(root / "apps") + _sources(root / "python" / "src")
    msgs = []
    for f in files:
        text = f.read_text(encoding="utf-8", errors="replace")
        lines = text.splitlines()
        for m in JOINT_LIST.finditer(text):
            items = [x.strip() for x in m.group(1).split(",") if x.strip()]
            if len(items) < JOINT_TABLE_MIN or not all(re.fullmatch(r"-?\d+", x) for x in items):
                continue
            if not all(-1 <= int(x) <= JOINT_INDEX_MAX for x in items):
                continue
            n = text.count("\n", 0, m.start())  # 0-based line
            if any(NOT_A_TABLE in lines[i] for i in (n - 1, n) if 0 <= i < len(lines)):
                continue
            msgs.append(f"joint table outside body: {f.relative_to(root)}:{n + 1} {{{', '.join(items[:6])}, ...}} "
                        f"({len(items)} joint indices); joint tables live in body/joint_sets.h (name the "
                        f"joints there and use them), or mark it '// {NOT_A_TABLE} (why)'")
    return msgs


def repeated_defaults(root):
    """A message per apps/ help text that repeats a numeric Options default (see the docstring)."""
    defaults = {}  # field -> [(value, header)]
    for f in _sources(root / "libsmplcap" / "include"):
        for name, value in OPTION_DEFAULT.findall(f.read_text(encoding="utf-8", errors="replace")):
            try:
                defaults.setdefault(name, []).append((float(value.strip().rstrip("fFlLuU")), f.name))
            except ValueError:
                pass
    msgs = []
    for f in _sources(root / "apps"):
        text = f.read_text(encoding="utf-8", errors="replace")
        for m in CLI_OPTION.finditer(text):
            field = m.group(1)[2:].replace("-", "_")
            if field not in defaults:
                continue
            help_text = "".join(re.findall(r'"((?:[^"\\]|\\.)*)"', m.group(2)))
            for a, b in HELP_DEFAULT.findall(help_text):
                try:
                    said = float(a or b)
                except ValueError:
                    continue
                for value, header in defaults[field]:
                    if value == said:
                        msgs.append(f"option default repeated: {f.relative_to(root)}:{text.count(chr(10), 0, m.start()) + 1} "
                                    f"{m.group(1)}'s help says {a or b}, the default of {field} in {header}; bind "
                                    f"the Options field and show it with ->capture_default_str()")
    return msgs


def unused(deps, private, allowed):
    used = {(m, d) for m in deps for d in deps[m]}
    used_private = {(m, h) for m, _, h in private}
    return sorted([f"{a} -> {b}" for a, b in allowed.edges if (a, b) not in used]
                  + [f"{a} -> {h}" for a, h in allowed.private if (a, h) not in used_private]
                  + [f"{a} -> *" for a in allowed.top if a not in deps])


def render(deps, private, allowed):
    lines = [BEGIN, "", "| module | depends on (from #includes) |", "|---|---|"]
    for mod in sorted(deps):
        lines.append(f"| {mod} | {', '.join(sorted(deps[mod])) or '—'} |")
    lines += ["", "```mermaid", "graph LR"]
    for mod in sorted(deps):
        for d in sorted(deps[mod]):
            lines.append(f"  {mod} --> {d}")
    lines += ["```", ""]
    headers = sorted({(m, h) for m, _, h in private})
    if headers:
        lines.append("Private headers included from another module (allowed in `tools/module_edges.txt`):")
        lines.append("")
        for m, h in headers:
            lines.append(f"- {m} → `src/{h}`: {allowed.private.get((m, h), 'NOT ALLOWED')}")
        lines.append("")
    if allowed.top:
        lines.append("Top modules (may depend on every module; nothing depends on them): "
                     + ", ".join(f"`{t}`" for t in sorted(allowed.top)) + ".")
        lines.append("")
    marked = allowed.layering()
    if marked:
        lines.append("Allowed edges that go against the layering (`[layering: …]` in `tools/module_edges.txt`):")
        lines.append("")
        for edge, status, reason in marked:
            lines.append(f"- **{edge}** ({status}): {reason}")
        lines.append("")
    lines.append(END)
    return "\n".join(lines)


def block_of(doc):
    i, j = doc.find(BEGIN), doc.find(END)
    return (i, j) if i >= 0 and j >= 0 else None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=pathlib.Path, default=TOOLS.parent,
                    help="repository root holding libsmplcap/ (default: this script's repository)")
    ap.add_argument("--edges", type=pathlib.Path, default=TOOLS / "module_edges.txt",
                    help="the allowed-edges file (default: tools/module_edges.txt beside this script)")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", nargs="?", const="", metavar="DOC")
    mode.add_argument("--write", metavar="DOC")
    mode.add_argument("--files", action="store_true")
    args = ap.parse_args(argv)

    lib = args.root / "libsmplcap"
    if not (lib / "src").is_dir():
        print(f"{lib}: no src/ folder", file=sys.stderr)
        return 2
    allowed = Allowed(args.edges)
    deps, private, leaks = scan(lib)

    if args.files:
        for mod, ds in sorted(deps.items()):
            for d, files in sorted(ds.items()):
                print(f"{mod} -> {d}: {', '.join(sorted(files))}")
        for mod, f, header in sorted(set(private)):
            print(f"{mod} -> {header} (private): {f}")
        for e in unused(deps, private, allowed):
            print(f"allowed, not used: {e}")
        return 0

    text = render(deps, private, allowed)
    if args.check is None and args.write is None:
        print(text)
        return 0

    msgs = violations(deps, private, leaks, allowed) + joint_tables(args.root) + repeated_defaults(args.root)
    for m in msgs:
        print(f"module_deps: {m}", file=sys.stderr)
    if msgs:
        print(f"module_deps: {len(msgs)} rule violation(s); an edge that is meant goes into "
              f"{args.edges} with its reason (docs/architecture.md, 'Module dependencies')", file=sys.stderr)
        return 1

    doc_path = pathlib.Path(args.write or args.check) if (args.write or args.check) else None
    if doc_path is None:
        return 0
    doc = doc_path.read_text(encoding="utf-8")
    span = block_of(doc)
    if args.write:
        if span is None:
            print(f"{doc_path}: no '{BEGIN}' ... '{END}' block to replace", file=sys.stderr)
            return 1
        doc_path.write_text(doc[:span[0]] + text + doc[span[1] + len(END):], encoding="utf-8")
        return 0
    current = doc[span[0]:span[1] + len(END)] if span else ""
    if current != text:
        print(f"{doc_path}: module dependency block is out of date; run "
              f"/usr/bin/python3 tools/module_deps.py --write {doc_path}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
