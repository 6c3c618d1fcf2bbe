# SPDX-License-Identifier: BSD-3-Clause
"""Every ```python block of README.md and docs/*.md runs, so an example that stops working fails CI.

How a page runs (the documented fixture, docs/python.md "Docs that run"):
- Its blocks run in order in one namespace (later blocks see earlier names, as in a notebook), with
  `torch`, `smplcap`, `pathlib` and `numpy as np` imported, in a fresh working folder that holds
  the files the docs name: `synthetic.h5`, `SMPL_NEUTRAL.pkl` and `models/smpl/SMPL_NEUTRAL.pkl`
  (the synthetic SMPL-format model: no real SMPL file is shipped), `resnet50.pth` (a randomly
  initialised torchvision ResNet-50 state dict), `generator.pt` (an untrained ResNet-18 generator
  checkpoint at 64 px), `configs/` (the repository's), `data/synthetic/`
  (small synthetic sets in the layout training/synthetic_small.sh writes) and `video/` (a small
  rendered two-camera clip with its OpenPose folders, from `make_synthetic_data(format="video")`;
  `video/cam0.mp4` is camera 0's frames as a video file).
- A block preceded by `<!-- docs-test: skip REASON -->` is skipped with that reason (a real SMPL
  file, a GPU); every skip is listed in the test's output.
- Shape comments are checked (issue 33): a top-level statement whose comment starts with shapes
  (`z = hmr.encode(x)  # [B, 2048]`, or after an arrow: `# x: [B, 3, 224, 224] → [B, 2048]`) must
  produce values of those shapes: an assignment's targets, an expression's value; several shapes
  for several values in order (`a, b  # [N, 3] [N]`), one shape for every tensor of several. Numbers
  must match; a letter (B, N, S, ...) stands for the same size everywhere on its page; a statement
  that names `S = 192` in its comment binds S.
"""
import ast
import io
import os
import pathlib
import re
import shutil
import tokenize

import pytest
import torch

import smplcap

REPO = pathlib.Path(__file__).resolve().parents[2]
PAGES = [REPO / "README.md"] + sorted((REPO / "docs").glob("*.md"))
_BLOCK = re.compile(r"(?:<!--\s*docs-test:\s*skip\s+(?P<why>.*?)\s*-->\s*\n)?```python\n(?P<code>.*?)```", re.S)


def blocks(page):
    """(line, code, skip reason or None) of each python block of `page`."""
    text = page.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start("code")) + 1, m.group("code"), m.group("why"))
            for m in _BLOCK.finditer(text)]


@pytest.fixture(scope="session")
def docs_fixture(tmp_path_factory):
    """The files the docs name (module docstring), made once per session."""
    import torchvision
    d = tmp_path_factory.mktemp("docs_fixture")
    smplcap.make_synthetic_model(str(d / "synthetic.h5"))
    smplcap.make_synthetic_model(str(d / "SMPL_NEUTRAL.pkl"))
    (d / "models" / "smpl").mkdir(parents=True)
    shutil.copy(d / "SMPL_NEUTRAL.pkl", d / "models" / "smpl" / "SMPL_NEUTRAL.pkl")
    torch.manual_seed(0)
    torch.save(torchvision.models.resnet50().state_dict(), d / "resnet50.pth")
    shutil.copytree(REPO / "configs", d / "configs")
    body = smplcap.SMPL(d / "synthetic.h5")
    small = dict(width=128, height=128, focal=240)
    for fmt, count, seed, folder in (("h36m", 16, 1, "h36m_train"), ("h36m", 8, 2, "h36m_val"),
                                     ("lsp", 8, 3, "lsp"), ("mocap", 64, 4, "mocap")):
        smplcap.data.make_synthetic_data(body, str(d / "data" / "synthetic" / folder), format=fmt, count=count,
                                         seed=seed, **small)
    smplcap.data.make_synthetic_data(body, str(d / "video"), format="video", count=12, seed=5, width=160,
                                     height=160, focal=300, keypoint_noise=1.0, keypoint_drop=0.05)
    with smplcap.io.VideoWriter(str(d / "video" / "cam0.mp4"), fps=25) as w:  # the recipe starts from a video file
        for frame in smplcap.io.FrameReader(d / "video" / "cam0"):
            w.write(frame)
    smplcap.save_checkpoint(d / "generator.pt", smplcap.Hmr(depth=18, input_size=64))
    return d


def _page_id(p):
    return str(p.relative_to(REPO))


_SHAPE = re.compile(r"\[\s*([A-Za-z0-9]+(?:\s*,\s*[A-Za-z0-9]+)*)\s*\]")


def shape_comment(comment):
    """The shapes a comment starts with (after its last arrow, if any): a list of tuples of ints or
    letters, or [] when it does not start with a shape."""
    text = comment.lstrip("#").strip()
    if "→" in text:
        text = text.rsplit("→", 1)[1].strip()
    shapes = []
    while True:
        m = _SHAPE.match(text)
        if not m:
            return shapes
        shapes.append(tuple(int(d) if d.isdigit() else d for d in re.split(r"\s*,\s*", m.group(1))))
        text = text[m.end():].lstrip()


def _comments(code):
    """{line: comment} of a block (tokenize: a '#' inside a string is not a comment)."""
    out = {}
    for tok in tokenize.generate_tokens(io.StringIO(code).readline):
        if tok.type == tokenize.COMMENT:
            out[tok.start[0]] = tok.string
    return out


def _shape_of(v):
    if isinstance(v, (torch.Size, tuple)) and all(isinstance(d, int) for d in v):
        return tuple(v)
    shape = getattr(v, "shape", None)
    return None if shape is None else tuple(shape)


def check_shapes(where, want, values, bound):
    """Asserts that `values` have the shapes `want` (shape_comment's), binding letters in `bound`;
    returns the number of values checked."""
    if len(want) == 1:  # every tensor, those in lists too (a list of frames, each [H, W, 3])
        flat = [e for v in values for e in (v if isinstance(v, list) else [v])]
        pairs = [(want[0], v) for v in flat if isinstance(v, torch.Tensor) or _shape_of(v) is not None]
    elif len(want) == len(values):
        pairs = list(zip(want, values))
    else:
        raise AssertionError(f"{where}: the comment gives {len(want)} shapes for {len(values)} values")
    assert pairs, f"{where}: a shape comment, but no tensor value to check it on"
    for w, v in pairs:
        got = _shape_of(v)
        assert got is not None, f"{where}: the comment says {list(w)}, the value ({type(v).__name__}) has no shape"
        assert len(got) == len(w), f"{where}: the comment says {list(w)}, the value is {list(got)}"
        for d, g in zip(w, got):
            if isinstance(d, int):
                assert d == g, f"{where}: the comment says {list(w)}, the value is {list(got)}"
            else:
                assert bound.setdefault(d, g) == g, (f"{where}: the comment says {list(w)} with {d} = {bound[d]} "
                                                     f"(earlier on the page), the value is {list(got)}")
    return len(pairs)


def run_block(code, filename, ns, bound):
    """Runs a block statement by statement in `ns`, checking the shape comments; returns the count
    of values checked."""
    tree = ast.parse(code, filename)
    comments = _comments(code)
    owner = {}  # comment line -> the last top-level statement covering it
    for i, stmt in enumerate(tree.body):
        # A compound statement (def, class, for, with) owns its header's comments only; those in
        # its body describe nested statements, which are not checked.
        body = getattr(stmt, "body", None)
        last = body[0].lineno - 1 if isinstance(body, list) and body else stmt.end_lineno
        for line in range(stmt.lineno, max(last, stmt.lineno) + 1):
            if line in comments:
                owner[line] = i
    checked = 0
    for i, stmt in enumerate(tree.body):
        want, where = [], None
        for line, j in sorted(owner.items()):
            if j == i and shape_comment(comments[line]):
                want, where = shape_comment(comments[line]), f"{filename} (+{line - 1}): {comments[line]!r}"
                for sym, size in re.findall(r"\b([A-Z])\s*=\s*(\d+)\b", comments[line]):
                    bound.setdefault(sym, int(size))
                break
        if isinstance(stmt, ast.Expr):
            value = eval(compile(ast.Expression(stmt.value), filename, "eval"), ns)
            values = list(value) if isinstance(stmt.value, ast.Tuple) else [value]
        else:
            exec(compile(ast.Module([stmt], []), filename, "exec"), ns)
            values = []
            if want:
                targets = stmt.targets[:1] if isinstance(stmt, ast.Assign) else [getattr(stmt, "target", None)]
                assert targets[0] is not None, f"{where}: a shape comment on a statement without a value"
                t = targets[0]
                values = [eval(ast.unparse(e), ns) for e in t.elts] if isinstance(t, ast.Tuple) else \
                    [eval(ast.unparse(t), ns)]
        if want:
            checked += check_shapes(where, want, values, bound)
    return checked


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p)], ids=_page_id)
def test_python_blocks_run(page, docs_fixture, tmp_path, monkeypatch):
    for entry in os.listdir(docs_fixture):
        os.symlink(docs_fixture / entry, tmp_path / entry)
    monkeypatch.chdir(tmp_path)
    import numpy as np
    ns = {"torch": torch, "smplcap": smplcap, "pathlib": pathlib, "np": np, "__name__": "__docs__"}
    skipped = []
    bound, checked = {}, 0
    for line, code, why in blocks(page):
        if why:
            skipped.append(f"{_page_id(page)}:{line}: {why}")
            continue
        try:
            checked += run_block(code, f"{page}:{line}", ns, bound)
        except Exception as e:  # name the page and line of the block that broke
            raise AssertionError(f"{_page_id(page)}, the python block at line {line} failed: "
                                 f"{type(e).__name__}: {e}") from e
    for s in skipped:
        print("skipped block", s)
    print(f"{_page_id(page)}: {checked} shape comment value(s) checked ({bound})")


def test_shape_comment_parser():
    assert shape_comment("# [B, 85]") == [("B", 85)]
    assert shape_comment("# x: [B,3,224,224] ImageNet-normalised → [B,2048]") == [("B", 2048)]
    assert shape_comment("# [1,N,3] [1,24,3] rest") == [(1, "N", 3), (1, 24, 3)]
    assert shape_comment("# whole frames [H, W, 3]") == []
    bound = {}
    assert check_shapes("t", [("N", 3)], [torch.zeros(4, 3)], bound) == 1 and bound == {"N": 4}
    with pytest.raises(AssertionError, match="N = 4"):
        check_shapes("t", [("N", 2)], [torch.zeros(5, 2)], bound)
    with pytest.raises(AssertionError, match="the value is"):
        check_shapes("t", [(2, 85)], [torch.zeros(2, 72)], {})
    ns = {"torch": torch}
    assert run_block("a = torch.zeros(2, 3)  # [B, 3]\nb, c = a, a[0]  # [B, 3] [3]\na.shape  # [2, 3]\n", "t", ns,
                     {}) == 4
    with pytest.raises(AssertionError, match="the value is"):
        run_block("d = 1; e = torch.zeros(2)  # [3]\n", "t", ns, {})


def test_every_skip_gives_a_reason():
    for page in PAGES:
        for line, _, why in blocks(page):
            assert why is None or len(why) > 10, f"{_page_id(page)}:{line}: a skipped block must say why"
