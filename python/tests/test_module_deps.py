# SPDX-License-Identifier: BSD-3-Clause
"""tools/module_deps.py --check: the module-edge rule fails on a planted edge (no build needed)."""
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = REPO / "tools" / "module_deps.py"


def run(*args):
    p = subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def write(root, rel, text):
    p = root / "libsmplcap" / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text, encoding="utf-8")


def fake_tree(root):
    """A minimal libsmplcap whose edges are all allowed: body -> core, train -> body, data -> io."""
    for mod in ("core", "body", "io", "data", "train"):
        write(root, f"include/smplcap/{mod}/{mod}.h", "#pragma once\n")
    write(root, "src/core/core.cpp", '#include "smplcap/core/core.h"\n')
    write(root, "src/body/body.cpp", '#include "smplcap/body/body.h"\n#include "smplcap/core/core.h"\n')
    write(root, "src/io/detail.h", "#pragma once\n")  # io's private header
    write(root, "src/io/io.cpp", '#include "io/detail.h"\n#include "detail.h"\n')
    write(root, "src/data/data.cpp", '#include "smplcap/io/io.h"\n')
    write(root, "src/train/train.cpp", '#include "smplcap/body/body.h"\n')


def test_real_tree_passes():
    rc, out = run("--check", REPO / "docs" / "architecture.md")
    assert rc == 0, out


def test_fake_tree_passes(tmp_path):
    fake_tree(tmp_path)
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 0, out


def test_planted_edge_and_private_header_fail(tmp_path):
    fake_tree(tmp_path)
    # body -> train goes against the layering (and would close a cycle train -> body -> train).
    write(tmp_path, "src/body/planted.cpp", '#include "smplcap/train/train.h"\n')
    # data includes io's private header, once through the src/ include dir, once by a relative path.
    write(tmp_path, "src/data/planted.cpp", '#include "io/detail.h"\n')
    write(tmp_path, "src/data/planted_rel.cpp", '#include "../io/detail.h"\n')
    rc, out = run("--root", tmp_path, "--check")
    print(out)
    assert rc == 1, out
    assert "new edge body -> train" in out and "src/body/planted.cpp" in out, out
    assert "src/data/planted.cpp includes io/detail.h, a private header of io" in out, out
    assert "src/data/planted_rel.cpp includes io/detail.h, a private header of io" in out, out
    # --write refuses while a rule fails.
    doc = tmp_path / "doc.md"
    doc.write_text("<!-- module-deps:begin (tools/module_deps.py) -->\n<!-- module-deps:end -->\n")
    rc, out = run("--root", tmp_path, "--write", doc)
    assert rc == 1 and "new edge body -> train" in out, out


def test_public_header_must_not_include_private_one(tmp_path):
    fake_tree(tmp_path)
    write(tmp_path, "include/smplcap/io/leak.h", '#include "io/detail.h"\n')
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 1 and "public header include/smplcap/io/leak.h includes the private header src/io/detail.h" in out, out


def test_top_module_wildcard(tmp_path):
    fake_tree(tmp_path)
    # demo -> * : demo may include every module ...
    write(tmp_path, "src/demo/demo.cpp", '#include "smplcap/train/train.h"\n#include "smplcap/data/data.h"\n')
    write(tmp_path, "include/smplcap/demo/demo.h", "#pragma once\n")
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 0, out
    # ... and nothing may include demo.
    write(tmp_path, "src/io/planted.cpp", '#include "smplcap/demo/demo.h"\n')
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 1 and "new edge io -> demo: demo is a top module" in out, out


def test_allowed_list_rules(tmp_path):
    fake_tree(tmp_path)
    edges = tmp_path / "edges.txt"
    edges.write_text("body -> core  # errors\ntrain -> body\nbody -> train  # cycle\nio -> demo  # no\n"
                     "demo -> *  # top\n")
    rc, out = run("--root", tmp_path, "--edges", edges, "--check")
    assert rc == 1, out
    assert "'train -> body' has no reason" in out, out
    assert "cycle: body -> train -> body" in out, out
    assert "'io -> demo': demo is a top module" in out, out


def test_planted_joint_table_outside_body_fails(tmp_path):
    fake_tree(tmp_path)
    table = "{10, 9, 8, 11, 12, 13, 4, 3, 2, 5, 6, 7, 1, -1, 0, 15, 14, 17, 16}"  # COCO-18 -> 19 keypoints
    write(tmp_path, "src/io/planted.cpp", f"constexpr int kCoco18[19] = {table};\n")
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 1 and "joint table outside body: libsmplcap/src/io/planted.cpp:1" in out, out
    # The same list in body (the joint table's room), or marked as not a joint table, passes; so do
    # short index lists and lists of larger numbers.
    (tmp_path / "libsmplcap/src/io/planted.cpp").unlink()
    write(tmp_path, "src/body/table.cpp", f"constexpr int kCoco18[19] = {table};\n")
    write(tmp_path, "src/io/marked.cpp", f"// module-deps: not a joint table (a test pattern)\nconst int k[] = {table};\n")
    write(tmp_path, "src/io/other.cpp", "const int mid[] = {2, 3};\nconst int q[] = {16, 11, 10, 16, 24, 40, 51, 61, 12, 12};\n")
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 0, out
    write(tmp_path, "../apps/cmd_x.cpp", f"const std::vector<int64_t> parents = {{-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8}};\n")
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 1 and "joint table outside body: apps/cmd_x.cpp:1" in out, out


def test_option_default_repeated_in_apps_fails(tmp_path):
    fake_tree(tmp_path)
    write(tmp_path, "include/smplcap/io/options.h",
          "struct RefineOptions {\n  TORCH_ARG(int64_t, iterations) = 100;\n  TORCH_ARG(double, lr) = 1e-3;\n};\n")
    app = tmp_path / "apps" / "cmd_x.cpp"
    app.parent.mkdir()
    app.write_text('cmd->add_option("--iterations", o->iterations(), "SGD iterations")->capture_default_str();\n'
                   'cmd->add_option("--lr", a->lr,\n                "SGD learning rate "\n                "(0.001)");\n')
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 1, out
    assert "option default repeated: apps/cmd_x.cpp:2 --lr's help says 0.001, the default of lr in options.h" in out, out
    assert "--iterations" not in out, out
    # A number that is not the default (a range, an example) passes.
    app.write_text('cmd->add_option("--lr", o->lr(), "SGD learning rate (try 0.01 for short clips)");\n'
                   'cmd->add_option("--iterations", o->iterations(), "SGD iterations (default 50 in --fast)");\n')
    rc, out = run("--root", tmp_path, "--check")
    assert rc == 0, out
