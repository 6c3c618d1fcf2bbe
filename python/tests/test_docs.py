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
  rendered two-camera clip with its OpenPose folders, from `make_synthetic_data(format="video")`).
- A block preceded by `<!-- docs-test: skip REASON -->` is skipped with that reason (a real SMPL
  file, a GPU); every skip is listed in the test's output.
"""
import os
import pathlib
import re
import shutil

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
    smplcap.save_checkpoint(d / "generator.pt", smplcap.Hmr(depth=18, input_size=64))
    return d


def _page_id(p):
    return str(p.relative_to(REPO))


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p)], ids=_page_id)
def test_python_blocks_run(page, docs_fixture, tmp_path, monkeypatch):
    for entry in os.listdir(docs_fixture):
        os.symlink(docs_fixture / entry, tmp_path / entry)
    monkeypatch.chdir(tmp_path)
    import numpy as np
    ns = {"torch": torch, "smplcap": smplcap, "pathlib": pathlib, "np": np, "__name__": "__docs__"}
    skipped = []
    for line, code, why in blocks(page):
        if why:
            skipped.append(f"{_page_id(page)}:{line}: {why}")
            continue
        try:
            exec(compile(code, f"{page}:{line}", "exec"), ns)
        except Exception as e:  # name the page and line of the block that broke
            raise AssertionError(f"{_page_id(page)}, the python block at line {line} failed: "
                                 f"{type(e).__name__}: {e}") from e
    for s in skipped:
        print("skipped block", s)


def test_every_skip_gives_a_reason():
    for page in PAGES:
        for line, _, why in blocks(page):
            assert why is None or len(why) > 10, f"{_page_id(page)}:{line}: a skipped block must say why"
