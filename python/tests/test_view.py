# SPDX-License-Identifier: BSD-3-Clause
"""The viewer page (view/page.h, docs/outputs.md "The viewer page"), opened from disk in headless
Chromium (Debian's package): it draws the mesh (pixels of the mesh's colour in the WebGL canvas),
moving the time slider changes the drawn frame, and the page logs no error; it fetches nothing."""
import json
import os
import pathlib
import re
import shutil
import subprocess

import pytest
import torch

smplcap = pytest.importorskip("smplcap")

NPM = pathlib.Path(os.environ.get("SMPLCAP_NPM_DIR", pathlib.Path.home() / ".cache" / "smplcap" / "npm"))


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    pytest.skip("Chromium is not installed (./dev.sh deps installs Debian's chromium): the viewer page was not "
                "opened in a browser")


@pytest.fixture(scope="module")
def folder(tmp_path_factory, synthetic_model_path):
    if not (NPM / "node_modules" / "three" / "build" / "three.module.js").exists():
        pytest.skip("three.js missing (./dev.sh deps installs the pinned three into SMPLCAP_NPM_DIR): no page to test")
    from test_export import turn_jump_motion
    d = tmp_path_factory.mktemp("view")
    body = smplcap.SMPL(synthetic_model_path, dtype="float64")
    poses, transl = turn_jump_motion()
    r = smplcap.mocap.synthetic_result(body._native, torch.tensor(poses), torch.zeros(1, 10, dtype=torch.float64),
                                       torch.tensor(transl), fps=30.0)
    r.model = str(synthetic_model_path)
    smplcap.io.write_capture_result(str(d / "result.h5"), r)
    # The folder smplcap capture leaves: its plots and overlay video (grey frames).
    smplcap.write_motion_outputs(str(d / "result.h5"), "", str(d), max_frames=0)
    return d


def selftest(browser, page):
    """Opens `page`#selftest in headless Chromium; returns (the run, the self-check's JSON)."""
    r = subprocess.run([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                        "--ignore-gpu-blocklist", "--disable-extensions", "--disable-background-networking",
                        "--no-first-run", "--window-size=1000,1000", "--virtual-time-budget=5000", "--dump-dom",
                        page.as_uri() + "#selftest"], capture_output=True, text=True, timeout=180)
    m = re.search(r'<pre id="selftest">([^<]*)</pre>', r.stdout)
    assert m and m.group(1), "the page did not run its self-check:\n" + r.stdout[-2000:] + r.stderr[-2000:]
    return r, json.loads(m.group(1))


def quality_panel(html):
    """The quality panel's cells: {field: (data-value as float, the text shown)}."""
    cells = re.findall(r'<td data-key="(\w+)" data-value="([^"]*)">([^<]*)</td>', html)
    return {k: (float(v), text) for k, v, text in cells}


def stand_step_motion(T=48):
    """Standing still, a 0.8 m step sideways with a 25 cm hop in the middle third, standing again."""
    import numpy as np
    t = np.arange(T)
    poses, transl = np.zeros((T, 72)), np.zeros((T, 3))
    s = np.clip((t - T // 3) / (T // 3), 0, 1)
    transl[:, 0] = 0.8 * s
    transl[:, 1] = 0.25 * np.sin(np.pi * s)
    return poses, transl


def test_view_page_shows_the_contacts_and_the_quality(synthetic_model_path, tmp_path):
    """A capture whose feet rest (mocap.assess_world found the floor and the contacts): the page marks
    the feet in contact (green discs under them in the canvas, none in a frame without contact), draws
    the contact strip, and its quality panel holds the result's report numbers."""
    if not (NPM / "node_modules" / "three" / "build" / "three.module.js").exists():
        pytest.skip("three.js missing (./dev.sh deps installs the pinned three into SMPLCAP_NPM_DIR): no page to test")
    browser = chromium()
    body = smplcap.SMPL(synthetic_model_path, dtype="float64")
    poses, transl = stand_step_motion()
    r = smplcap.mocap.synthetic_result(body._native, torch.tensor(poses), torch.zeros(1, 10, dtype=torch.float64),
                                       torch.tensor(transl), fps=30.0)
    r.model = str(synthetic_model_path)
    r, floor = smplcap.mocap.assess_world(body._native, r)
    assert floor["found"] and r.contacts is not None
    contacts = r.contacts.bool()
    assert contacts.any() and not contacts.all(1).all()  # both kinds of frame exist
    report = r.report
    report["detections_flagged"] = 3  # as if the detection check had repaired three frames
    r.report = report
    smplcap.io.write_capture_result(str(tmp_path / "result.h5"), r)  # the contacts travel through the file
    page = pathlib.Path(smplcap.view(tmp_path))
    html = page.read_text()
    assert 'id="no-contacts"' not in html
    n_contact = int(re.search(r'data-frames-in-contact="(\d+)"', html).group(1))
    assert n_contact == int(contacts.any(1).sum())
    panel = quality_panel(html)
    for key in ("jitter", "foot_sliding_mm", "below_floor_fraction", "floor_tilt_deg", "contact_frames",
                "detections_flagged"):
        assert panel[key][0] == float(report[key]), key  # 17 digits: the same double
        assert panel[key][1] != "not measured", key
    assert panel["jitter"][1].startswith(f"{report['jitter']:.2f}")
    assert panel["detections_flagged"][1] == "3"
    run, got = selftest(browser, page)
    print("contact page in Chromium:", got)
    assert got["errors"] == [], got["errors"]
    first_contact = int(torch.nonzero(contacts.any(1))[0])
    first_free = int(torch.nonzero(~contacts.any(1))[0])
    assert got["contact_frame"] == first_contact and got["free_frame"] == first_free
    assert got["green_pixels_contact"] > 100  # the discs under the feet are drawn
    assert got["green_pixels_free"] == 0      # and gone when no foot is in contact
    m = re.search(r'<span id="contact-now" data-frame="(\d+)" data-contacts="(\d+)">', run.stdout)
    assert m and int(m.group(1)) == got["frame"] and int(m.group(2)) == int(contacts[got["frame"]].sum())


def test_view_page_draws_the_mesh_and_the_slider_moves_it(folder):
    browser = chromium()
    page = pathlib.Path(smplcap.view(folder))
    assert page == folder / "view.html"
    html = page.read_text()
    # Self-contained: every script inline (the import map holds data: URLs only), the plots inlined.
    imports = json.loads(re.search(r'<script type="importmap">(.*?)</script>', html, re.S).group(1))["imports"]
    assert imports and all(u.startswith("data:text/javascript;base64,") for u in imports.values())
    assert not re.search(r'<script[^>]+src=', html) and not re.search(r'(src|href)="https?:', html)
    pngs = sorted(p.name for p in folder.glob("*.png"))
    assert pngs and html.count('src="data:image/png;base64,') == len(pngs)
    video = next(p.name for p in folder.iterdir() if p.name.startswith("overlay."))
    assert f'<video id="video" src="{video}"' in html
    # This result was never assessed (and its motion never rests): the page says there are no contacts,
    # and the quality panel says what was not measured.
    assert 'id="no-contacts"' in html and 'id="contact-strip"' not in html
    assert quality_panel(html)["foot_sliding_mm"][1] == "not measured"
    r, got = selftest(browser, page)
    print("viewer page in Chromium:", got)
    assert got["errors"] == [], got["errors"]
    assert got["revision"] == "187"
    assert got["mesh_pixels_first"] > 2000 and got["mesh_pixels_middle"] > 2000  # the mesh is drawn (of 640x480)
    assert got["frame"] == 24 and got["changed_pixels"] > 2000  # the slider moved the body
    assert "Uncaught" not in r.stderr


def test_view_refuses_what_it_cannot_show(folder, tmp_path):
    with pytest.raises(smplcap.IoError, match="no capture result"):
        smplcap.view(tmp_path)
    with pytest.raises(smplcap.IoError, match="three.js is not there"):
        smplcap.view(folder, tmp_path / "v.html", npm_dir=tmp_path / "nowhere")
    assert not (tmp_path / "v.html").exists()
    r = smplcap.io.read_capture_result(str(folder / "result.h5"))
    with pytest.raises(smplcap.ConfigError, match="out="):
        smplcap.view(r)
    out = pathlib.Path(smplcap.view(r, tmp_path / "mem.html"))
    assert out.exists() and out.stat().st_size > 1_000_000  # three.js inlined
