# SPDX-License-Identifier: BSD-3-Clause
"""The bad-input matrix (docs/bad_input.md, issue 18): each input a user brings (body model, dataset
annotations, OpenPose folder, video / frame folder, BVH, capture result, checkpoint, YAML config,
MoveNet model files) broken in each way that applies (missing, empty, truncated, wrong type, wrong
shape, NaN/Inf, huge declared size, non-UTF-8 path, no person, mismatched frame counts). Every case
asserts the error class and that the message names the file (or key) and what was expected; the CLI
cases assert exit status 1, one "smplcap: error:" line naming the file, and no traceback, internal
error or signal. Cells whose test lives elsewhere (tests/ GoogleTest, other python/tests files) are
cited in the doc, not repeated here."""
import json
import os
import pathlib
import re
import shutil
import struct
import subprocess
import zipfile
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
import torch

import smplcap
from models_util import require_movenet
from cli_util import cli  # noqa: E402

E = smplcap


# --------------------------------------------------------------------------------------------------
# Good inputs, built once; each case breaks a copy.

@pytest.fixture(scope="module")
def good(tmp_path_factory, synthetic_model_path):
    d = tmp_path_factory.mktemp("good")
    g = SimpleNamespace(dir=d, model={"h5": synthetic_model_path})
    for ext in ("npz", "pkl"):
        g.model[ext] = str(d / f"model.{ext}")
        smplcap.convert_model(synthetic_model_path, g.model[ext])
    g.arrays = smplcap.io.read_array_dict(synthetic_model_path)
    body = smplcap.SMPL(synthetic_model_path)
    g.sets = {}
    for fmt in ("lsp", "mpii", "coco", "h36m", "video"):
        g.sets[fmt] = smplcap.data.make_synthetic_data(body, str(d / fmt), format=fmt, count=4, seed=1, width=64,
                                                       height=64, focal=120)
    g.sets["h36m_npz"] = str(pathlib.Path(g.sets["h36m"]).with_suffix(".npz"))
    assert os.path.exists(g.sets["h36m_npz"])
    g.frames = str(d / "video" / "cam0")
    g.openpose = str(d / "video" / "openpose_cam0")
    # A capture result of 10 frames (the frame folder has 4) and its BVH.
    body64 = smplcap.SMPL(synthetic_model_path, dtype="float64")
    T = 10
    poses = torch.zeros(T, 72, dtype=torch.float64)
    poses[:, 50] = torch.linspace(0, 1, T)
    transl = torch.zeros(T, 3, dtype=torch.float64)
    transl[:, 1] = 0.9
    r = smplcap.mocap.synthetic_result(body64, poses, torch.zeros(1, 10, dtype=torch.float64), transl, width=64,
                                       height=64)
    g.result = str(d / "result.h5")
    smplcap.io.write_capture_result(g.result, r)
    g.bvh = str(d / "motion.bvh")
    smplcap.bvh.write(g.bvh, g.result)
    g.video = smplcap.mocap.write_overlay_video(body64, g.result, g.frames,
                                                str(d / "overlay.mp4"), side_view=False)
    g.checkpoint = str(d / "generator.pt")
    smplcap.save_checkpoint(g.checkpoint, smplcap.Hmr(depth=18, input_size=32))
    g.config = str(d / "tiny.yaml")
    pathlib.Path(g.config).write_text(
        f"run: {{dir: {d / 'run'}, threads: 1, seed: 3, log_every: 1, checkpoint_every: 0}}\n"
        "model: {depth: 18, input_size: 32}\n"
        f"data:\n  train: [{{path: {g.sets['h36m']}, format: h36m}}]\n  batch_size: 4\n  num_workers: 0\n"
        "optim:\n  epochs_adam: 1\n  epochs_sgd: 0\n  steps_per_epoch: 1\n  lr_generator: 1.0e-4\n")
    return g


def movenet_dir():
    """The folder of movenet-lightning.json/.bin (fetched by ./dev.sh deps; models_util.require_movenet)."""
    return os.path.dirname(require_movenet("lightning"))


# --------------------------------------------------------------------------------------------------
# Builders: each takes (g, d) -- the good inputs and an empty folder -- and returns the bad path.

def _w(d, name, data):
    p = d / name
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(p)


def _cut(path, frac=0.5):
    b = pathlib.Path(path).read_bytes()
    return b[:int(len(b) * frac)]


def _copy(src, d, name):
    p = d / name
    (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, p)
    return str(p)


def _h5_edit(src, d, name, fn):
    p = _copy(src, d, name)
    with h5py.File(p, "a") as f:
        fn(f)
    return p


def _replace(f, key, value):
    del f[key]
    f[key] = value


def _model_variant(name, **change):
    def make(g, d):
        arrays = dict(g.arrays)
        for k, v in change.items():
            if v is None:
                del arrays[k]
            else:
                arrays[k] = v(g.arrays[k].clone())
        p = str(d / name)
        smplcap.io.write_array_dict(p, arrays)
        return p
    return make


def _set(idx, value):
    def f(t):
        t[idx] = value
        return t
    return f


def _npy(descr, shape, data=b"\0" * 64):
    hdr = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}".encode()
    hdr += b" " * (118 - len(hdr)) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(hdr)) + hdr + data


def _huge_npz(g, d):
    """The model .npz with v_template.npy declaring 99999999999 x 3 doubles over 64 bytes."""
    p = d / "huge.npz"
    with zipfile.ZipFile(g.model["npz"]) as src, zipfile.ZipFile(p, "w") as z:
        for n in src.namelist():
            z.writestr(n, _npy("<f8", "(99999999999, 3)") if n == "v_template.npy" else src.read(n))
    return str(p)


def _huge_h5(src, name, key, shape):
    """A copy of `src` whose dataset `key` declares `shape` (chunked, never written: 0 bytes stored)."""
    def make(g, d):
        def f(h):
            dt = h[key].dtype if key in h else "f8"
            del h[key]
            h.create_dataset(key, shape=shape, dtype=dt, chunks=(1,) + tuple(shape[1:]))
        return _h5_edit(src(g), d, name, f)
    return make


def _mat_joints(dims, data):
    """A MAT v5 file holding one double array 'joints' of `dims` with `data` bytes (uncompressed)."""
    def tag(t, payload):
        return struct.pack("<II", t, len(payload)) + payload + b"\0" * (-len(payload) % 8)
    body = (tag(6, struct.pack("<II", 6, 0)) + tag(5, struct.pack(f"<{len(dims)}i", *dims)) + tag(1, b"joints")
            + tag(9, data))
    hdr = b"MATLAB 5.0 MAT-file, smplcap test".ljust(116) + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    return hdr + struct.pack("<II", 14, len(body)) + body


def _savemat(name, value):
    def make(g, d):
        import scipy.io
        p = str(d / name)
        scipy.io.savemat(p, {"joints": value(g)})
        return p
    return make


def _lsp_joints(g):
    import scipy.io
    return scipy.io.loadmat(g.sets["lsp"])["joints"]


def _lsp_poison(v):
    def f(g):
        j = _lsp_joints(g).copy()
        j[0, 3, 1] = v
        return j
    return f


def _nan_checkpoint(g, d):
    """The good checkpoint with one NaN in its first generator parameter."""
    h = smplcap.Hmr.load(g.checkpoint)
    next(h.parameters()).data.view(-1)[0] = float("nan")
    p = str(d / "nan.pt")
    smplcap.save_checkpoint(p, h)
    return p


def _coco(name, fn):
    def make(g, d):
        c = json.loads(pathlib.Path(g.sets["coco"]).read_text())
        fn(c)
        return _w(d, name, json.dumps(c))
    return make


def _npz_edit(name, fn):
    def make(g, d):
        z = dict(np.load(g.sets["h36m_npz"]))
        fn(z)
        p = str(d / name)
        np.savez(p, **z)
        return p
    return make


def _op_folder(fn):
    """A copy of the OpenPose folder with its second file changed by fn(path)."""
    def make(g, d):
        p = _copy(g.openpose, d, "openpose")
        files = sorted(pathlib.Path(p).glob("*_keypoints.json"))
        fn(files[1])
        return p
    return make


def _op_json(fn):
    def change(f):
        j = json.loads(f.read_text())
        fn(j)
        f.write_text(json.dumps(j))
    return _op_folder(change)


def _bvh_lines(fn):
    def make(g, d):
        lines = pathlib.Path(g.bvh).read_text().splitlines()
        fn(lines, lines.index("MOTION"))
        return _w(d, "bad.bvh", "\n".join(lines) + "\n")
    return make


def _bvh_value(value):
    def f(lines, m):
        v = lines[m + 3].split()
        v[5] = value
        lines[m + 3] = " ".join(v)
    return f


def _text_until(path, marker, extra=0):
    """The text of `path` cut `extra` characters after the start of `marker`."""
    t = pathlib.Path(path).read_text()
    return t[:t.index(marker) + extra]


def _yaml(name, old, new):
    def make(g, d):
        t = pathlib.Path(g.config).read_text()
        assert old in t
        return _w(d, name, t.replace(old, new))
    return make


def _movenet(json_fn=None, bin_bytes=None, drop=()):
    def make(g, d):
        src = movenet_dir()
        out = d / "models"
        out.mkdir()
        j = pathlib.Path(src, "movenet-lightning.json").read_text()
        b = pathlib.Path(src, "movenet-lightning.bin").read_bytes()
        if json_fn is not None:
            j = json_fn(j)
        if bin_bytes is not None:
            b = bin_bytes(b)
        if "json" not in drop:
            (out / "movenet-lightning.json").write_text(j)
        if "bin" not in drop:
            (out / "movenet-lightning.bin").write_bytes(b)
        return str(out)
    return make


def _manifest(fn):
    def f(text):
        j = json.loads(text)
        fn(j["weightsManifest"][0]["weights"])
        return json.dumps(j)
    return f


# --------------------------------------------------------------------------------------------------
# The Python API: (row, failure kind, builder, reader, error class, message parts). "{name}" in a
# message part is the bad file's (or folder's) base name.

READERS = {
    "model": lambda p: smplcap.SMPL(p),
    "lsp": lambda p: smplcap.data.read_annotations(p, format="lsp"),
    "mpii_mat": lambda p: smplcap.data.read_annotations(p, format="mpii_mat"),
    "mpii": lambda p: smplcap.data.read_annotations(p, format="mpii"),
    "coco": lambda p: smplcap.data.read_annotations(p, format="coco"),
    "h36m": lambda p: smplcap.data.read_annotations(p, format="h36m"),
    "openpose": lambda p: smplcap.io.read_openpose(p),
    "bvh": lambda p: smplcap.io.read_bvh(p),
    "result": lambda p: smplcap.io.read_capture_result(p),
    "checkpoint": lambda p: smplcap.Hmr.load(p),
    "checkpoint_r18": lambda p: smplcap.load_checkpoint(p, smplcap.Hmr(depth=18, input_size=32)),
    "config": lambda p: smplcap.resolve_config(p),
    "movenet": lambda p: smplcap.keypoints.MoveNet(models_dir=p),
}

EMPTY = {"h5": (E.FormatError, "not an HDF5 file"), "npz": (E.FormatError, "not a valid zip archive"),
         "pkl": (E.FormatError, "empty file, expected a pickle")}
TRUNCATED = {"h5": (E.FormatError, "a damaged or truncated HDF5 file"),
             "npz": (E.FormatError, "not a valid zip archive"), "pkl": (E.FormatError, "truncated pickle")}

CASES = []
for ext in ("h5", "npz", "pkl"):
    CASES += [
        (f"model.{ext}", "missing", lambda g, d, e=ext: str(d / f"none.{e}"), "model", E.IoError,
         ["{name}", "no such file"]),
        (f"model.{ext}", "empty", lambda g, d, e=ext: _w(d, f"empty.{e}", b""), "model", EMPTY[ext][0],
         ["{name}", EMPTY[ext][1]]),
        (f"model.{ext}", "truncated", lambda g, d, e=ext: _w(d, f"cut.{e}", _cut(g.model[e])), "model",
         TRUNCATED[ext][0], ["{name}", TRUNCATED[ext][1]]),
    ]
CASES += [
    ("model", "wrong type", lambda g, d: _w(d, "text.h5", "hello\n"), "model", E.FormatError,
     ["{name}", "not an HDF5 file"]),
    ("model", "wrong type", lambda g, d: (d / "folder.npz").mkdir() or str(d / "folder.npz"), "model", E.IoError,
     ["{name}", "is a folder, expected a file"]),
    ("model", "wrong type", lambda g, d: _copy(g.result, d, "result_as_model.h5"), "model", E.FormatError,
     ["{name}", "missing key 'v_template'", "template vertices"]),
    ("model", "wrong type", lambda g, d: _copy(g.model["h5"], d, "model.json"), "model", E.FormatError,
     ["{name}", "unknown model file extension '.json'", ".pkl, .npz, .h5"]),
    ("model", "wrong shape", _model_variant("shape.npz", v_template=lambda t: t[:, :2].contiguous()), "model",
     E.FormatError, ["{name}", "key 'v_template' must be [N, 3], got [6890, 2]"]),
    ("model", "wrong shape", _model_variant("faces.npz", f=lambda t: t + 100000), "model", E.FormatError,
     ["{name}", "key 'f' has vertex indices outside [0, 6890)"]),
    ("model", "wrong shape", _model_variant("weights20.npz", weights=lambda t: t[:, :20].contiguous()), "model",
     E.FormatError, ["{name}", "key 'weights' must be [N=6890, J=24] (J: the joints of 'kintree_table'), got [6890, 20]"]),
    ("model", "wrong shape", _model_variant("nokey.h5", J_regressor=None), "model", E.FormatError,
     ["{name}", "missing key 'J_regressor'"]),
    ("model", "NaN/Inf", _model_variant("nan.h5", v_template=_set((5, 1), float("nan"))), "model", E.FormatError,
     ["{name}", "key 'v_template' contains NaN or infinite values"]),
    ("model", "NaN/Inf", _model_variant("inf.npz", weights=_set((0, 0), float("inf"))), "model", E.FormatError,
     ["{name}", "key 'weights' contains NaN or infinite values"]),
    ("model.npz", "huge", _huge_npz, "model", E.FormatError,
     ["{name}", "key 'v_template': data truncated", "2399999999976 bytes needed"]),
    ("model.pkl", "huge", lambda g, d: _w(d, "huge.pkl", b"\x80\x04\x8e" + struct.pack("<Q", 2 ** 62) + b"abc"),
     "model", E.FormatError, ["{name}", "truncated pickle"]),
    ("model.h5", "huge", _huge_h5(lambda g: g.model["h5"], "huge.h5", "v_template", (2 ** 40, 3)), "model",
     E.FormatError, ["{name}", "'/v_template': its shape needs 26388279066624 bytes, but the file stores 0 bytes"]),

    ("lsp.mat", "missing", lambda g, d: str(d / "none.mat"), "lsp", E.IoError, ["LSP: no such file or folder", "{name}"]),
    ("lsp.mat", "empty", lambda g, d: _w(d, "empty.mat", b""), "lsp", E.FormatError,
     ["{name}", "no variable 'joints' (the file holds no readable variable: empty, or cut short?)"]),
    ("lsp.mat", "truncated", lambda g, d: _w(d, "cut.mat", _cut(g.sets["lsp"], 0.25)), "lsp", E.FormatError,
     ["{name}", "truncated MAT file: the compressed variable at byte 128 declares", "cut short?"]),
    ("lsp.mat", "truncated", lambda g, d: _w(d, "cut.mat", _cut(g.sets["lsp"], 0.9)), "lsp", E.FormatError,
     ["{name}", "truncated MAT file: the compressed variable at byte 128 declares", "cut short?"]),
    ("lsp.mat", "truncated", lambda g, d: _w(d, "cut.mat", pathlib.Path(g.sets["lsp"]).read_bytes()[:130]), "lsp",
     E.FormatError, ["{name}", "no variable 'joints'"]),
    ("lsp.mat", "wrong type", lambda g, d: _w(d, "text.mat", "hello"), "lsp", E.FormatError,
     ["{name}", "not a MAT file (expected a MATLAB 5 or 7.3 .mat; the file has 5 bytes)"]),
    ("lsp.mat", "wrong type", _savemat("str.mat", lambda g: "hello"), "lsp", E.FormatError,
     ["{name}", "'joints' must be a 3-D numeric array"]),
    ("lsp.mat", "wrong shape", _savemat("shape.mat", lambda g: _lsp_joints(g)[:2]), "lsp", E.FormatError,
     ["{name}", "'joints' is 2x14x4, expected 3x14xN (LSP) or 14x3xN (LSP-extended)"]),
    ("lsp.mat", "NaN/Inf", _savemat("nan.mat", _lsp_poison(np.nan)), "lsp", E.FormatError,
     ["{name}", "sample 1 (images/im0002.jpg) has non-finite labels"]),
    ("lsp.mat", "NaN/Inf", _savemat("inf.mat", _lsp_poison(np.inf)), "lsp", E.FormatError,
     ["{name}", "sample 1 (images/im0002.jpg) has non-finite labels"]),
    ("lsp.mat", "huge", lambda g, d: _w(d, "huge.mat", _mat_joints([3, 14, 10 ** 9], b"\0" * 8)), "lsp",
     E.FormatError, ["{name}", "'joints': declares 42000000000 elements, more than the file's data can hold"]),

    ("mpii.mat", "missing", lambda g, d: str(d / "none.mat"), "mpii_mat", E.IoError,
     ["MPII: no such file or folder", "{name}"]),
    ("mpii.mat", "empty", lambda g, d: _w(d, "empty.mat", b""), "mpii_mat", E.FormatError,
     ["{name}", "no variable 'RELEASE'"]),
    ("mpii.mat", "wrong type", lambda g, d: _w(d, "text.mat", "hello"), "mpii_mat", E.FormatError,
     ["{name}", "not a MAT file"]),
    ("mpii.mat", "wrong type", lambda g, d: _copy(g.sets["lsp"], d, "lsp_joints.mat"), "mpii_mat", E.FormatError,
     ["{name}", "no variable 'RELEASE'"]),

    ("mpii.h5", "missing", lambda g, d: str(d / "none.h5"), "mpii", E.IoError, ["MPII: no such file or folder", "{name}"]),
    ("mpii.h5", "empty", lambda g, d: _w(d, "empty.h5", b""), "mpii", E.FormatError, ["{name}", "not an HDF5 file"]),
    ("mpii.h5", "truncated", lambda g, d: _w(d, "cut.h5", _cut(g.sets["mpii"])), "mpii", E.FormatError,
     ["{name}", "a damaged or truncated HDF5 file"]),
    ("mpii.h5", "wrong type", lambda g, d: _copy(g.sets["h36m"], d, "h36m.h5"), "mpii", E.FormatError,
     ["{name}", "'part' has shape [4, 24, 3], expected [N, 16, 2]"]),
    ("mpii.h5", "wrong shape",
     lambda g, d: _h5_edit(g.sets["mpii"], d, "shape.h5", lambda f: _replace(f, "part", f["part"][:, :, :1])), "mpii",
     E.FormatError, ["{name}", "'part' has shape [4, 16, 1], expected [N, 16, 2]"]),
    ("mpii.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.sets["mpii"], d, "nan.h5", lambda f: f["part"].__setitem__((1, 3, 0), np.nan)), "mpii",
     E.FormatError, ["{name}", "sample 1 (images/000000002.jpg) has non-finite labels"]),
    ("mpii.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.sets["mpii"], d, "center.h5", lambda f: f["center"].__setitem__((1, 0), np.inf)), "mpii",
     E.FormatError, ["{name}: 'center' row 1 (images/000000002.jpg) is (inf, ",
                     "; expected finite numbers (1 of 4 rows are not)"]),
    ("mpii.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.sets["mpii"], d, "scale.h5", lambda f: f["scale"].__setitem__(0, np.nan)), "mpii",
     E.FormatError, ["{name}: 'scale' row 0 (images/000000001.jpg) is nan; expected finite numbers (1 of 4 rows are not)"]),
    ("mpii.h5", "mismatched",
     lambda g, d: _h5_edit(g.sets["mpii"], d, "rows.h5", lambda f: _replace(f, "center", f["center"][:3])), "mpii",
     E.FormatError, ["{name}: 'center' has shape [3, 2], expected [N, 2] with N = 4 (the rows of 'part')"]),
    ("mpii.h5", "mismatched",
     lambda g, d: _h5_edit(g.sets["mpii"], d, "rows.h5", lambda f: _replace(f, "scale", np.ones(5))), "mpii",
     E.FormatError, ["{name}: 'scale' has shape [5], expected [N] with N = 4 (the rows of 'part')"]),
    ("mpii.h5", "huge", _huge_h5(lambda g: g.sets["mpii"], "huge.h5", "part", (2 ** 34, 16, 2)), "mpii", E.FormatError,
     ["{name}", "'/part': its shape needs 4398046511104 bytes, but the file stores 0 bytes"]),

    ("coco.json", "missing", lambda g, d: str(d / "none.json"), "coco", E.IoError,
     ["COCO: no such file or folder", "{name}"]),
    ("coco.json", "empty", lambda g, d: _w(d, "empty.json", b""), "coco", E.FormatError,
     ["{name}", "not valid JSON", "unexpected end of input"]),
    ("coco.json", "truncated", lambda g, d: _w(d, "cut.json", _cut(g.sets["coco"])), "coco", E.FormatError,
     ["{name}", "not valid JSON", "unexpected end of input"]),
    ("coco.json", "wrong type", lambda g, d: _w(d, "list.json", "[1, 2, 3]"), "coco", E.FormatError,
     ["{name}", "expected a COCO object with 'images' and 'annotations'"]),
    ("coco.json", "wrong type", _coco("noann.json", lambda c: c.pop("annotations")), "coco", E.FormatError,
     ["{name}", "expected a COCO object with 'images' and 'annotations'"]),
    ("coco.json", "wrong type",
     _coco("annobj.json", lambda c: c.__setitem__("annotations", {"0": c["annotations"][0]})), "coco", E.FormatError,
     ["{name}", "'images' and 'annotations' must be lists, got array and object"]),
    ("coco.json", "wrong type", _coco("annnum.json", lambda c: c["annotations"].__setitem__(0, 7)), "coco",
     E.FormatError, ["{name}", "annotation 0 is number, expected an object"]),
    ("coco.json", "wrong type", _coco("imgnum.json", lambda c: c["images"].__setitem__(0, "x.jpg")), "coco",
     E.FormatError, ["{name}", "image 0 is string, expected an object with 'id' and 'file_name'"]),
    ("coco.json", "wrong shape",
     _coco("shape.json", lambda c: c["annotations"][0].__setitem__("keypoints", c["annotations"][0]["keypoints"][:30])),
     "coco", E.FormatError, ["{name}", "annotation 0 (id 1) has 30 keypoint values, expected 51"]),
    ("coco.json", "NaN/Inf", _coco("nan.json", lambda c: c["annotations"][0]["keypoints"].__setitem__(33, float("nan"))),
     "coco", E.FormatError, ["{name}", "not valid JSON", "invalid literal"]),
    ("coco.json", "NaN/Inf", _coco("inf.json", lambda c: c["annotations"][0]["keypoints"].__setitem__(33, float("inf"))),
     "coco", E.FormatError, ["{name}", "not valid JSON", "invalid literal"]),
    ("coco.json", "mismatched", _coco("noimg.json", lambda c: c["annotations"][0].__setitem__("image_id", 999)),
     "coco", E.FormatError, ["{name}", "annotation 0 refers to unknown image_id 999"]),

    ("h36m.h5", "missing", lambda g, d: str(d / "none.h5"), "h36m", E.IoError, ["H36M: no such file or folder", "{name}"]),
    ("h36m.npz", "missing", lambda g, d: str(d / "none.npz"), "h36m", E.IoError, ["SPIN npz: no such file", "{name}"]),
    ("h36m.h5", "empty", lambda g, d: _w(d, "empty.h5", b""), "h36m", E.FormatError, ["{name}", "not an HDF5 file"]),
    ("h36m.npz", "empty", lambda g, d: _w(d, "empty.npz", b""), "h36m", E.FormatError,
     ["{name}", "not a valid zip archive"]),
    ("h36m.h5", "truncated", lambda g, d: _w(d, "cut.h5", _cut(g.sets["h36m"], 0.9)), "h36m", E.FormatError,
     ["{name}", "a damaged or truncated HDF5 file"]),
    ("h36m.npz", "truncated", lambda g, d: _w(d, "cut.npz", _cut(g.sets["h36m_npz"], 0.9)), "h36m", E.FormatError,
     ["{name}", "not a valid zip archive"]),
    ("h36m.h5", "wrong type", lambda g, d: _copy(g.sets["mpii"], d, "mpii.h5"), "h36m", E.FormatError,
     ["{name}", "'part' has 16 joints; expected 24 (SPIN), 17 (H36M), 14 (LSP) or 19"]),
    ("h36m.h5", "wrong shape",
     lambda g, d: _h5_edit(g.sets["h36m"], d, "shape.h5", lambda f: _replace(f, "pose", f["pose"][:, :70])), "h36m",
     E.FormatError, ["{name}", "'pose' has shape [4, 70], expected [N, 72]"]),
    ("h36m.npz", "wrong shape", _npz_edit("shape.npz", lambda z: z.__setitem__("pose", z["pose"][:, :70])), "h36m",
     E.FormatError, ["{name}", "'pose' has shape [4, 70], expected [N, 72]"]),
    ("h36m.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.sets["h36m"], d, "nan.h5", lambda f: f["pose"].__setitem__((1, 3), np.nan)), "h36m",
     E.FormatError, ["{name}", "sample 1 (images/S1_Synthetic.cam0_000002.jpg) has non-finite labels"]),
    ("h36m.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.sets["h36m"], d, "inf.h5", lambda f: f["S"].__setitem__((2, 3, 0), np.inf)), "h36m",
     E.FormatError, ["{name}", "sample 2 (images/S1_Synthetic.cam0_000003.jpg) has non-finite labels"]),
    ("h36m.h5", "huge", _huge_h5(lambda g: g.sets["h36m"], "huge.h5", "S", (2 ** 34, 24, 4)), "h36m", E.FormatError,
     ["{name}", "'/S': its shape needs 13194139533312 bytes, but the file stores 0 bytes"]),
    ("h36m.h5", "mismatched", lambda g, d: _h5_edit(g.sets["h36m"], d, "mism.h5", lambda f: _replace(f, "S", f["S"][:2])),
     "h36m", E.FormatError, ["{name}", "'S' has 2 rows, 'imgname' 4"]),
    ("h36m.npz", "mismatched", _npz_edit("mism.npz", lambda z: z.__setitem__("S", z["S"][:2])), "h36m", E.FormatError,
     ["{name}", "'S' has 2 rows, 'imgname' 4"]),

    ("openpose", "missing", lambda g, d: str(d / "none"), "openpose", E.IoError,
     ["{name}", "not a folder of OpenPose *_keypoints.json files"]),
    ("openpose", "empty", lambda g, d: (d / "nothing").mkdir() or str(d / "nothing"), "openpose", E.IoError,
     ["{name}", "no *_keypoints.json files"]),
    ("openpose", "empty", _op_folder(lambda f: f.write_bytes(b"")), "openpose", E.FormatError,
     ["frame_000000000001_keypoints.json", "not valid JSON", "unexpected end of input"]),
    ("openpose", "truncated", _op_folder(lambda f: f.write_bytes(f.read_bytes()[:200])), "openpose", E.FormatError,
     ["frame_000000000001_keypoints.json", "not valid JSON"]),
    ("openpose", "wrong type", _op_folder(lambda f: f.write_text("[1, 2, 3]")), "openpose", E.FormatError,
     ["frame_000000000001_keypoints.json", "an OpenPose file needs a 'people' list"]),
    ("openpose", "wrong type", lambda g, d: _copy(sorted(pathlib.Path(g.openpose).iterdir())[0], d, "one_keypoints.json"),
     "openpose", E.IoError, ["{name}", "not a folder of OpenPose *_keypoints.json files"]),
    ("openpose", "wrong shape",
     _op_json(lambda j: j["people"][0].__setitem__("pose_keypoints_2d", j["people"][0]["pose_keypoints_2d"][:40])),
     "openpose", E.FormatError,
     ["frame_000000000001_keypoints.json", "people[0].pose_keypoints_2d has 40 values; expected x, y, confidence "
      "triples of BODY_25 (75) or COCO-18 (54)"]),
    ("openpose", "NaN/Inf", _op_folder(lambda f: f.write_text(f.read_text().replace("0.9", "NaN", 1))), "openpose",
     E.FormatError, ["frame_000000000001_keypoints.json", "not valid JSON", "invalid literal"]),

    ("bvh", "missing", lambda g, d: str(d / "none.bvh"), "bvh", E.IoError, ["{name}", "no such file"]),
    ("bvh", "empty", lambda g, d: _w(d, "empty.bvh", b""), "bvh", E.FormatError,
     ["{name}:1: unexpected end of file, expected HIERARCHY"]),
    ("bvh", "truncated", lambda g, d: _w(d, "cut.bvh", _cut(g.bvh)), "bvh", E.FormatError,
     ["{name}:", "values, expected 75 (the channels of the HIERARCHY)"]),
    ("bvh", "truncated",
     lambda g, d: _w(d, "cut.bvh", pathlib.Path(g.bvh).read_text()[:pathlib.Path(g.bvh).read_text().index("MOTION")]),
     "bvh", E.FormatError, ["{name}:", "unexpected end of file"]),
    ("bvh", "wrong type", lambda g, d: _w(d, "json.bvh", '{"a": 1}'), "bvh", E.FormatError,
     ["{name}:1: expected HIERARCHY, got '{'"]),
    ("bvh", "wrong shape", _bvh_lines(lambda l, m: l.__setitem__(m + 3, " ".join(l[m + 3].split()[:-5]))), "bvh",
     E.FormatError, ["bad.bvh:", "frame 0 has 70 values, expected 75 (the channels of the HIERARCHY)"]),
    ("bvh", "wrong type", _bvh_lines(_bvh_value("x")), "bvh", E.FormatError, ["bad.bvh:", "not a number: 'x'"]),
    ("bvh", "NaN/Inf", _bvh_lines(_bvh_value("nan")), "bvh", E.FormatError,
     ["bad.bvh:145: frame 0, channel 5 (pelvis Yrotation): not a finite number: 'nan'"]),
    ("bvh", "NaN/Inf", _bvh_lines(_bvh_value("-inf")), "bvh", E.FormatError,
     ["bad.bvh:145: frame 0, channel 5 (pelvis Yrotation): not a finite number: '-inf'"]),
    ("bvh", "NaN/Inf", _bvh_lines(lambda l, m: l.__setitem__(m + 2, "Frame Time: 0")), "bvh", E.FormatError,
     ["bad.bvh:144: the frame time after 'Frame Time:' must be > 0 seconds, got '0'"]),
    ("bvh", "NaN/Inf", _bvh_lines(lambda l, m: l.__setitem__(m + 2, "Frame Time: -0.04")), "bvh", E.FormatError,
     ["bad.bvh:144: the frame time after 'Frame Time:' must be > 0 seconds, got '-0.04'"]),
    ("bvh", "NaN/Inf", _bvh_lines(lambda l, m: l.__setitem__(m + 2, "Frame Time: inf")), "bvh", E.FormatError,
     ["bad.bvh:144: expected the frame time (seconds) after 'Frame Time:', got 'inf' (not a finite number)"]),
    ("bvh", "huge", _bvh_lines(lambda l, m: l.__setitem__(m + 1, "Frames: 99999999999999")), "bvh", E.FormatError,
     ["bad.bvh:", "'Frames: 99999999999999' but the file ends after 10 frame lines"]),
    ("bvh", "mismatched", _bvh_lines(lambda l, m: l.__setitem__(m + 1, "Frames: 20")), "bvh", E.FormatError,
     ["bad.bvh:", "'Frames: 20' but the file ends after 10 frame lines"]),

    ("result.h5", "missing", lambda g, d: str(d / "none.h5"), "result", E.IoError, ["{name}", "no such file"]),
    ("result.h5", "empty", lambda g, d: _w(d, "empty.h5", b""), "result", E.FormatError, ["{name}", "not an HDF5 file"]),
    ("result.h5", "truncated", lambda g, d: _w(d, "cut.h5", _cut(g.result, 0.95)), "result", E.FormatError,
     ["{name}", "a damaged or truncated HDF5 file"]),
    ("result.h5", "wrong type", lambda g, d: _copy(g.model["h5"], d, "model_as_result.h5"), "result", E.FormatError,
     ["{name}", "a capture result needs the dataset 'theta' [N, 85] or all of 'poses' [N, 72], 'betas' [N, 10] and "
      "'cameras' [N, 3]"]),
    ("result.h5", "wrong shape",
     lambda g, d: _h5_edit(g.result, d, "shape.h5", lambda f: _replace(f, "theta", f["theta"][:, :80])), "result",
     E.FormatError, ["{name}", "dataset 'theta' must be [N, 85], has [10, 80]"]),
    ("result.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.result, d, "fps.h5", lambda f: f.attrs.__setitem__("fps", np.nan)), "result", E.FormatError,
     ["{name}", "'fps' must be finite and >= 0 (0 = unknown), got nan"]),
    ("result.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.result, d, "nan.h5", lambda f: f["theta"].__setitem__((3, 10), np.nan)), "result",
     E.FormatError, ["{name}: dataset 'theta' holds a non-finite value (nan) at frame 3, column 10 (1 of 10 frames); "
                     "expected finite SMPL parameters"]),
    ("result.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.result, d, "posenan.h5", lambda f: [f[k].__setitem__((4, c), np.nan)
                                                                 for k, c in (("theta", 13), ("poses", 10))]),
     "result", E.FormatError, ["{name}: dataset 'theta' holds a non-finite value (nan) at frame 4, column 13"]),
    ("result.h5", "NaN/Inf",
     lambda g, d: _h5_edit(g.result, d, "caminf.h5", lambda f: f["cameras"].__setitem__((3, 0), np.inf)), "result",
     E.FormatError, ["{name}: dataset 'cameras' holds a non-finite value (inf) at frame 3, column 0"]),
    ("result.h5", "huge", _huge_h5(lambda g: g.result, "huge.h5", "theta", (2 ** 36, 85)), "result", E.FormatError,
     ["{name}", "'/theta': its shape needs ", " bytes, but the file stores 0 bytes"]),
    ("result.h5", "mismatched",
     lambda g, d: _h5_edit(g.result, d, "mism.h5", lambda f: _replace(f, "frame_index", f["frame_index"][:5])), "result",
     E.FormatError, ["{name}", "'frame_index' must be [N] with N = 10, got [5]"]),

    ("checkpoint.pt", "missing", lambda g, d: str(d / "none.pt"), "checkpoint", E.IoError,
     ["cannot open checkpoint", "{name}", "no such file"]),
    ("checkpoint.pt", "empty", lambda g, d: _w(d, "empty.pt", b""), "checkpoint", E.FormatError,
     ["{name}", "not a smplcap checkpoint", "not a ZIP archive"]),
    ("checkpoint.pt", "NaN/Inf", _nan_checkpoint, "checkpoint", E.FormatError,
     ["{name}: checkpoint 'generator' parameter '", "holds 1 non-finite value (first: nan at flat index 0); "
      "expected finite weights"]),
    ("checkpoint.pt", "truncated", lambda g, d: _w(d, "cut.pt", _cut(g.checkpoint, 0.9)), "checkpoint", E.FormatError,
     ["{name}", "not a smplcap checkpoint", "failed finding central directory"]),
    ("checkpoint.pt", "wrong type", lambda g, d: _copy(g.model["npz"], d, "model.pt"), "checkpoint", E.FormatError,
     ["{name}", "not a smplcap checkpoint"]),
    ("checkpoint.pt", "wrong type", lambda g, d: torch.save({"a": torch.ones(3)}, d / "torch_save.pt") or
     str(d / "torch_save.pt"), "checkpoint", E.FormatError, ["{name}", "not a smplcap checkpoint"]),
    ("checkpoint.pt", "wrong shape",
     lambda g, d: smplcap.save_checkpoint(str(d / "r34.pt"), smplcap.Hmr(depth=34, input_size=32)) or str(d / "r34.pt"),
     "checkpoint_r18", E.FormatError, ["{name} [generator]: unexpected keys: encoder.layer1.2."]),

    ("config.yaml", "missing", lambda g, d: str(d / "none.yaml"), "config", FileNotFoundError, ["{name}"]),
    ("config.yaml", "truncated", lambda g, d: _w(d, "cut.yaml", _text_until(g.config, "epochs_sgd", 4)), "config",
     E.ConfigError, ["{name}", "unknown config key 'optim.epoc'"]),
    ("config.yaml", "truncated", lambda g, d: _w(d, "cut.yaml", _text_until(g.config, "input_size: 32}", 14)), "config",
     E.ConfigError, ["{name}", "not valid YAML"]),
    ("config.yaml", "wrong type", lambda g, d: _w(d, "list.yaml", "- 1\n- 2\n"), "config", E.ConfigError,
     ["{name}", "expected a map of sections (run, model, data, optim, loss, dist)"]),
    ("config.yaml", "wrong type", _yaml("typo.yaml", "depth: 18", "depth: eighteen"), "config", E.ConfigError,
     ["{name}", "config key 'model.depth'", "expected an integer, got 'eighteen'"]),
    ("config.yaml", "wrong shape", _yaml("list.yaml", "batch_size: 4", "batch_size: [4, 2]"), "config", E.ConfigError,
     ["{name}", "config key 'data.batch_size': expected an integer, got a list"]),
    ("config.yaml", "wrong shape", _yaml("unknown.yaml", "batch_size: 4", "bacth_size: 4"), "config", E.ConfigError,
     ["{name}", "unknown config key 'data.bacth_size' (did you mean 'data.batch_size'?)"]),
    ("config.yaml", "NaN/Inf", _yaml("nan.yaml", "lr_generator: 1.0e-4", "lr_generator: .nan"), "config", E.ConfigError,
     ["{name}", "config key 'optim.lr_generator': must be a finite number > 0, got nan"]),
    ("config.yaml", "NaN/Inf", _yaml("inf.yaml", "lr_generator: 1.0e-4", "lr_generator: .inf"), "config", E.ConfigError,
     ["{name}", "config key 'optim.lr_generator': must be a finite number > 0, got inf"]),
    ("config.yaml", "huge", _yaml("huge.yaml", "batch_size: 4", "batch_size: 99999999999999999999"), "config",
     E.ConfigError, ["{name}", "config key 'data.batch_size': expected an integer, got '99999999999999999999'"]),
    ("config.yaml", "huge", _yaml("neg.yaml", "batch_size: 4", "batch_size: -3"), "config", E.ConfigError,
     ["{name}", "config key 'data.batch_size': must be > 0, got -3"]),
    ("config.yaml", "huge", _yaml("big.yaml", "batch_size: 4", "batch_size: 2000000000"), "config", E.ConfigError,
     ["{name}", "config key 'data.batch_size': must be <= 65536 (the images of one training step), got 2000000000"]),

    ("movenet", "missing", lambda g, d: str(d / "none"), "movenet", E.IoError,
     ["none/movenet-lightning.json does not exist", "tools/fetch_models.sh"]),
    ("movenet", "missing", _movenet(drop=("bin",)), "movenet", E.IoError,
     ["movenet-lightning.bin: no such file", "tools/fetch_models.sh"]),
    ("movenet", "empty", _movenet(json_fn=lambda j: ""), "movenet", E.FormatError,
     ["movenet-lightning.json: not valid JSON"]),
    ("movenet", "empty", _movenet(bin_bytes=lambda b: b""), "movenet", E.FormatError,
     ["movenet-lightning.json: weight 'StatefulPartitionedCall/ExpandDims_2/dim' ends at byte 4 but the weight "
      "shards hold only 0 bytes"]),
    ("movenet", "truncated", _movenet(bin_bytes=lambda b: b[:len(b) // 2]), "movenet", E.FormatError,
     ["movenet-lightning.json: weight '", "but the weight shards hold only 2325108 bytes"]),
    ("movenet", "truncated", _movenet(json_fn=lambda j: j[:len(j) // 2]), "movenet", E.FormatError,
     ["movenet-lightning.json: not valid JSON"]),
    ("movenet", "wrong type", _movenet(json_fn=lambda j: "[1, 2, 3]"), "movenet", E.FormatError,
     ["movenet-lightning.json: not a JSON object"]),
    ("movenet", "wrong type", _movenet(json_fn=lambda j: '{"format": "graph-model"}'), "movenet", E.FormatError,
     ["movenet-lightning.json: no modelTopology object"]),
    ("movenet", "wrong type", _movenet(json_fn=_manifest(lambda w: w[1].__setitem__("dtype", "complex64"))), "movenet",
     E.FormatError, ["movenet-lightning.json: weight '", "has dtype 'complex64' (supported: float32, int32, bool)"]),
    ("movenet", "wrong shape", _movenet(json_fn=_manifest(lambda w: w[1].__setitem__("shape", [3, 3, 24, 2]))),
     "movenet", E.FormatError, ["movenet-lightning.json: weight '", "but the weight shards hold only 4650216 bytes"]),
    ("movenet", "wrong shape", _movenet(bin_bytes=lambda b: b + b"\0" * 100), "movenet", E.FormatError,
     ["movenet-lightning.json: the weights manifest describes 4650216 bytes but the weight shards hold 4650316"]),
    ("movenet", "huge", _movenet(json_fn=_manifest(lambda w: w[1].__setitem__("shape", [2 ** 31, 2 ** 31, 24, 1]))),
     "movenet", E.FormatError, ["movenet-lightning.json: weight '", "shape too large"]),
    ("movenet", "huge", _movenet(json_fn=_manifest(lambda w: w[1].__setitem__("shape", [-3, 3, 24, 1]))), "movenet",
     E.FormatError, ["movenet-lightning.json: weight '", "negative dimension in shape"]),
]


def _case_id(c):
    return f"{c[0]}-{c[1]}-{c[3]}"


def _ids(cases):
    seen = {}
    out = []
    for c in cases:
        k = _case_id(c).replace(" ", "_")
        seen[k] = seen.get(k, 0) + 1
        out.append(k if seen[k] == 1 else f"{k}{seen[k]}")
    return out


@pytest.mark.parametrize("row,kind,make,reader,exc,parts", CASES, ids=_ids(CASES))
def test_python_api_errors(good, tmp_path, row, kind, make, reader, exc, parts):
    path = make(good, tmp_path)
    name = os.path.basename(path)
    with pytest.raises(exc) as info:
        READERS[reader](path)
    assert type(info.value) is exc, f"{row} {kind}: {type(info.value).__name__}, expected {exc.__name__}: {info.value}"
    msg = str(info.value)
    for part in parts:
        part = part.replace("{name}", name)
        assert part in msg, f"{row} {kind}: {part!r} not in {msg!r}"


# --------------------------------------------------------------------------------------------------
# The CLI: exit status 1, the message on stderr naming the file and what was expected, no traceback,
# no internal error, no signal.

def run_cli(args, cwd=None, timeout=180):
    return subprocess.run([os.fsencode(cli()), b"--threads", b"1", *map(os.fsencode, args)], capture_output=True,
                          timeout=timeout, cwd=cwd)


def cli_fails(args, *parts, cwd=None):
    r = run_cli(args, cwd=cwd)
    err = r.stderr.decode("utf-8", "backslashreplace")
    assert r.returncode == 1, f"smplcap {args}: exit status {r.returncode} (1 expected; < 0 is a signal)\n{err}"
    for bad in ("internal error", "Traceback", "terminate called", "Exception raised from", "Segmentation"):
        assert bad not in err, f"smplcap {args}: {bad!r} on stderr\n{err}"
    errors = [line for line in err.splitlines() if line.startswith("smplcap: error: ")]
    assert len(errors) == 1, f"smplcap {args}: {len(errors)} 'smplcap: error:' lines, expected exactly one\n{err}"
    last = errors[0]
    for part in parts:
        assert part in last, f"smplcap {args}: {part!r} not in {last!r}"
    return last


def _capture_args(g, d, video, keypoints, checkpoint=None, model=None):
    return ["capture", video, "--keypoints", keypoints, "--checkpoint", checkpoint or g.checkpoint,
            "--model", model or g.model["h5"], "--out", str(d / "out"), "--iterations", "1", "--no-overlay"]


def _grey_frames(d, n=2):
    out = d / "grey"
    out.mkdir()
    for i in range(n):
        smplcap.io.write_image(str(out / f"f_{i:03d}.png"), torch.full((64, 64, 3), 128, dtype=torch.uint8))
    return str(out)


CLI_CASES = [
    # (row, kind, args(g, d) -> list, message parts(g, d) -> list)
    ("model.pkl", "truncated", lambda g, d: ["convert-model", _w(d, "cut.pkl", _cut(g.model["pkl"])), str(d / "o.h5")],
     lambda g, d: ["cut.pkl: truncated pickle"]),
    ("model.h5", "wrong shape",
     lambda g, d: ["body-demo", "--model", _model_variant("shape.h5", v_template=lambda t: t[:, :2].contiguous())(g, d),
                   "--out", str(d / "o")], lambda g, d: ["shape.h5: key 'v_template' must be [N, 3]"]),
    ("lsp.mat", "NaN/Inf", lambda g, d: ["data-info", _savemat("nan.mat", _lsp_poison(np.nan))(g, d), "--format", "lsp"],
     lambda g, d: ["nan.mat: sample 1 (images/im0002.jpg) has non-finite labels"]),
    ("lsp.mat", "truncated", lambda g, d: ["data-info", _w(d, "cut.mat", _cut(g.sets["lsp"], 0.25)), "--format", "lsp"],
     lambda g, d: ["cut.mat: truncated MAT file: the compressed variable at byte 128 declares"]),
    ("mpii.h5", "mismatched",
     lambda g, d: ["data-info", _h5_edit(g.sets["mpii"], d, "rows.h5", lambda f: _replace(f, "center", f["center"][:3])),
                   "--format", "mpii"],
     lambda g, d: ["rows.h5: 'center' has shape [3, 2], expected [N, 2] with N = 4 (the rows of 'part')"]),
    ("mpii.h5", "truncated", lambda g, d: ["data-info", _w(d, "cut.h5", _cut(g.sets["mpii"])), "--format", "mpii"],
     lambda g, d: ["cut.h5: a damaged or truncated HDF5 file"]),
    ("coco.json", "wrong type",
     lambda g, d: ["data-info", _w(d, "latin1.json", pathlib.Path(g.sets["coco"]).read_text().replace(
         "000000000001.jpg", "\u00e9.jpg").encode("latin-1")), "--format", "coco"],
     lambda g, d: ["latin1.json: not valid JSON", "ill-formed UTF-8 byte"]),
    ("h36m.npz", "mismatched",
     lambda g, d: ["data-info", _npz_edit("mism.npz", lambda z: z.__setitem__("S", z["S"][:2]))(g, d), "--format", "h36m"],
     lambda g, d: ["mism.npz: 'S' has 2 rows, 'imgname' 4"]),
    ("openpose", "wrong shape",
     lambda g, d: _capture_args(g, d, g.frames, _op_json(lambda j: j["people"][0].__setitem__(
         "pose_keypoints_2d", j["people"][0]["pose_keypoints_2d"][:40]))(g, d)),
     lambda g, d: ["frame_000000000001_keypoints.json: people[0].pose_keypoints_2d has 40 values; expected"]),
    ("openpose", "no person",
     lambda g, d: _capture_args(g, d, g.frames, _no_people(_copy(g.openpose, d, "openpose"))),
     lambda g, d: [f"{g.frames}: no frame has a person with at least 2 keypoints"]),
    ("video", "missing", lambda g, d: ["detect", str(d / "none.mp4"), "--out", str(d / "kp")],
     lambda g, d: ["none.mp4: no such video file or image folder"]),
    ("video", "empty", lambda g, d: ["detect", _w(d, "empty.mp4", b""), "--out", str(d / "kp")],
     lambda g, d: ["empty.mp4: OpenCV cannot open this video"]),
    ("video", "empty", lambda g, d: _capture_args(g, d, (d / "noimg").mkdir() or str(d / "noimg"), g.openpose),
     lambda g, d: ["noimg: no .png/.jpg/.bmp images in this folder"]),
    ("video", "truncated", lambda g, d: ["detect", _w(d, "cut.mp4", _cut(g.video)), "--out", str(d / "kp")],
     lambda g, d: ["cut.mp4: OpenCV cannot open this video"]),
    ("video", "wrong type", lambda g, d: ["detect", _copy(g.result, d, "result.mp4"), "--out", str(d / "kp")],
     lambda g, d: ["result.mp4: OpenCV cannot open this video"]),
    ("video", "wrong type",
     lambda g, d: _capture_args(g, d, _frames_with(g, d, "frame_000001.jpg", b"not a jpeg"), g.openpose),
     lambda g, d: ["frame_000001.jpg: cannot decode the image (not an image, or truncated)"]),
    ("video", "empty",
     lambda g, d: ["detect", _frames_with(g, d, "frame_000002.jpg", b""), "--out", str(d / "kp"), "--max-frames", "3"],
     lambda g, d: ["frame_000002.jpg: cannot decode the image (not an image, or truncated)"]),
    ("video", "truncated",  # GAP-10: libjpeg would decode half a frame with a warning only
     lambda g, d: ["detect", _frames_with(g, d, "frame_000002.jpg", _cut(pathlib.Path(g.frames) / "frame_000002.jpg", 0.6)),
                   "--out", str(d / "kp"), "--max-frames", "3"],
     lambda g, d: ["frame_000002.jpg: truncated JPEG (no end-of-image marker after its last scan"]),
    ("bvh", "wrong type", lambda g, d: ["compare", g.result, _copy(g.result, d, "result.bvh")],
     lambda g, d: ["result.bvh:1: expected HIERARCHY, got '"]),
    ("bvh", "NaN/Inf", lambda g, d: ["compare", g.result, _bvh_lines(_bvh_value("nan"))(g, d)],
     lambda g, d: ["bad.bvh:145: frame 0, channel 5 (pelvis Yrotation): not a finite number: 'nan'"]),
    ("bvh", "truncated", lambda g, d: ["compare", g.result, _w(d, "cut.bvh", _cut(g.bvh))],
     lambda g, d: ["cut.bvh:", "values, expected 75 (the channels of the HIERARCHY)"]),
    ("result.h5", "wrong shape",
     lambda g, d: ["export-bvh", _h5_edit(g.result, d, "shape.h5", lambda f: _replace(f, "theta", f["theta"][:, :80])),
                   str(d / "o.bvh")], lambda g, d: ["shape.h5: dataset 'theta' must be [N, 85], has [10, 80]"]),
    ("result.h5", "wrong type", lambda g, d: ["fuse", g.result, _copy(g.model["h5"], d, "model.h5"), "--out",
                                              str(d / "f.h5")], lambda g, d: ["model.h5: a capture result needs"]),
    ("result.h5", "NaN/Inf",
     lambda g, d: ["export-bvh", _h5_edit(g.result, d, "nan.h5", lambda f: [f[k].__setitem__((6, c), np.nan)
                                                                        for k, c in (("theta", 13), ("poses", 10))]),
                   str(d / "o.bvh")],
     lambda g, d: ["nan.h5: dataset 'theta' holds a non-finite value (nan) at frame 6, column 13"]),
    ("result.h5", "truncated",
     lambda g, d: ["motion-outputs", _w(d, "cut.h5", _cut(g.result)), "--out", str(d / "o"), "--no-overlay"],
     lambda g, d: ["cut.h5: a damaged or truncated HDF5 file"]),
    ("checkpoint.pt", "truncated",
     lambda g, d: ["predict", "--checkpoint", _w(d, "cut.pt", _cut(g.checkpoint)), "--model", g.model["h5"], "--image",
                   str(pathlib.Path(g.frames) / "frame_000000.jpg"), "--out", str(d / "o")],
     lambda g, d: ["cut.pt: not a smplcap checkpoint"]),
    ("checkpoint.pt", "NaN/Inf",
     lambda g, d: ["predict", "--checkpoint", _nan_checkpoint(g, d), "--model", g.model["h5"], "--image",
                   str(pathlib.Path(g.frames) / "frame_000000.jpg"), "--out", str(d / "o")],
     lambda g, d: ["nan.pt: checkpoint 'generator' parameter '", "holds 1 non-finite value"]),
    ("checkpoint.pt", "wrong type",
     lambda g, d: _capture_args(g, d, g.frames, g.openpose, checkpoint=_copy(g.model["npz"], d, "model.pt")),
     lambda g, d: ["model.pt: not a smplcap checkpoint"]),
    ("config.yaml", "missing", lambda g, d: ["train", "--config", str(d / "none.yaml")],
     lambda g, d: ["none.yaml: config file not found"]),
    ("config.yaml", "wrong type", lambda g, d: ["evaluate", "--checkpoint", g.checkpoint, "--config",
                                                _w(d, "binary.yaml", b"\x89HDF\r\n\x1a\n\x00\x00\xff\xfe")],
     lambda g, d: ["binary.yaml: not valid YAML"]),
    ("config.yaml", "empty", lambda g, d: ["train", "--config", _w(d, "empty.yaml", b"")],
     lambda g, d: ["config key 'data.train': no training dataset given"]),
    ("config.yaml", "NaN/Inf",
     lambda g, d: ["train", "--config", g.config, "--set", "optim.lr_generator=.nan", "--set", f"run.dir={d / 'run'}"],
     lambda g, d: ["config key 'optim.lr_generator': must be a finite number > 0, got nan"]),
    ("config.yaml", "huge",
     lambda g, d: ["train", "--config", g.config, "--set", "data.batch_size=2000000000", "--set", f"run.dir={d / 'run'}"],
     lambda g, d: ["config key 'data.batch_size': must be <= 65536 (the images of one training step), got 2000000000"]),
    ("movenet", "truncated",
     lambda g, d: ["detect", g.frames, "--out", str(d / "kp"), "--models", _movenet(bin_bytes=lambda b: b[:1000])(g, d)],
     lambda g, d: ["movenet-lightning.json: weight '", "but the weight shards hold only 1000 bytes"]),
]


def _no_people(folder):
    for f in pathlib.Path(folder).glob("*_keypoints.json"):
        f.write_text(json.dumps({"version": 1.3, "people": []}))
    return str(folder)


def _frames_with(g, d, name, data):
    p = _copy(g.frames, d, "frames")
    (pathlib.Path(p) / name).write_bytes(data)
    return p


# The commands whose last positional argument is an output file.
_POSITIONAL_OUTPUT = ("convert-model", "export-bvh")


def named_outputs(args, g):
    """The outputs a command line names: the value of --out, the output file of convert-model /
    export-bvh, and a run folder given with --set run.dir=."""
    args = [str(a) for a in args]
    out = [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--out"]
    if args[0] in _POSITIONAL_OUTPUT:
        out.append([a for a in args[1:] if not a.startswith("-")][1])
    out += [a.split("=", 1)[1] for a in args if a.startswith("run.dir=")]
    return out


_SENTINEL = b"an earlier output: a failed command must leave it as it is\n"
_AGAIN_DONE = set()  # the commands run over existing outputs


@pytest.mark.parametrize("row,kind,args,parts", CLI_CASES, ids=_ids([(c[0], c[1], None, "cli") for c in CLI_CASES]))
def test_cli_errors(good, tmp_path, row, kind, args, parts):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    a = args(good, tmp_path)
    outputs = named_outputs(a, good)
    # data-info, compare and evaluate write nothing here; train without --set run.dir writes the run
    # folder its config names (a missing / empty config: none; the default would be in cwd).
    assert outputs or a[0] in ("data-info", "compare", "evaluate", "train"), f"{row} {kind}: no output found in {a}"
    pre = [o for o in outputs if os.path.exists(o)]
    assert not pre, f"{row} {kind}: outputs exist before the command ran: {pre}"
    cli_fails(a, *parts(good, tmp_path), cwd=cwd)
    assert not any(cwd.iterdir()), f"{row} {kind}: the failed command wrote into its working folder"
    assert not (tmp_path / "run").exists()
    for o in outputs:
        assert not os.path.exists(o), f"{row} {kind}: the failed command left its output {o}"
    # Again over existing outputs (a file's bytes, a folder holding one file): left byte-identical.
    # Once per command (the first of its cases that runs), to keep the matrix cheap.
    if not outputs or a[0] in _AGAIN_DONE:
        return
    _AGAIN_DONE.add(a[0])
    d2 = tmp_path / "again"
    d2.mkdir()
    a = args(good, d2)
    for o in named_outputs(a, good):
        p = pathlib.Path(o)
        if p.suffix:
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(_SENTINEL)
        else:
            p.mkdir(parents=True, exist_ok=True)
            (p / "earlier.txt").write_bytes(_SENTINEL)
    cli_fails(a, cwd=cwd)
    for o in named_outputs(a, good):
        p = pathlib.Path(o)
        if p.suffix:
            assert p.read_bytes() == _SENTINEL, f"{row} {kind}: the failed command changed the existing {o}"
        else:
            assert sorted(os.listdir(p)) == ["earlier.txt"] and (p / "earlier.txt").read_bytes() == _SENTINEL, (
                f"{row} {kind}: the failed command wrote into the existing folder {o}: {sorted(os.listdir(p))}")
    for o in named_outputs(a, good):
        p = pathlib.Path(o)
        shutil.rmtree(p) if p.is_dir() else p.unlink()


# --------------------------------------------------------------------------------------------------
# Non-UTF-8 paths: the CLI takes file names as bytes; a good file under such a name works.

NON_UTF8 = b"\xff\xfe"


def _bytes_copy(src, d, stem, suffix=b""):
    dst = os.path.join(os.fsencode(str(d)), stem + NON_UTF8 + suffix)
    (shutil.copytree if os.path.isdir(src) else shutil.copy)(os.fsencode(src), dst)
    return dst


UTF8_CASES = [
    ("model", lambda g, d: [b"convert-model", _bytes_copy(g.model["h5"], d, b"m", b".h5"),
                            os.path.join(os.fsencode(str(d)), b"o" + NON_UTF8 + b".npz")]),
    ("lsp.mat", lambda g, d: [b"data-info", _bytes_copy(g.sets["lsp"], d, b"j", b".mat"), b"--format", b"lsp"]),
    ("coco.json", lambda g, d: [b"data-info", _bytes_copy(g.sets["coco"], d, b"c", b".json"), b"--format", b"coco"]),
    ("h36m.h5", lambda g, d: [b"data-info", _bytes_copy(g.sets["h36m"], d, b"h", b".h5"), b"--format", b"h36m"]),
    ("openpose+video", lambda g, d: [b"capture", _bytes_copy(g.frames, d, b"frames"), b"--keypoints",
                                     _bytes_copy(g.openpose, d, b"kp"), b"--checkpoint",
                                     _bytes_copy(g.checkpoint, d, b"g", b".pt"), b"--model",
                                     _bytes_copy(g.model["npz"], d, b"m", b".npz"), b"--out",
                                     os.path.join(os.fsencode(str(d)), b"out" + NON_UTF8), b"--iterations", b"1",
                                     b"--no-overlay"]),
    # comparison.json names the inputs: their non-UTF-8 bytes are written as U+FFFD.
    ("bvh+result", lambda g, d: [b"compare", _bytes_copy(g.result, d, b"r", b".h5"),
                                 _bytes_copy(g.bvh, d, b"b", b".bvh"), b"--out",
                                 os.path.join(os.fsencode(str(d)), b"cmp" + NON_UTF8)]),
    ("result.h5", lambda g, d: [b"export-bvh", _bytes_copy(g.result, d, b"r", b".h5"),
                                os.path.join(os.fsencode(str(d)), b"o" + NON_UTF8 + b".bvh")]),
    # The config's name and the run folder (the log and the checkpoint's JSON write U+FFFD for the bytes).
    ("config.yaml", lambda g, d: [b"train", b"--config", _bytes_copy(g.config, d, b"c", b".yaml"), b"--set",
                                  b"run.dir=" + os.path.join(os.fsencode(str(d)), b"run" + NON_UTF8)]),
    ("movenet", lambda g, d: [b"detect", g.frames, b"--out", str(d / "kp"), b"--max-frames", b"1", b"--models",
                              _bytes_copy(movenet_dir(), d, b"models")]),
]


@pytest.mark.parametrize("row,args", UTF8_CASES, ids=[c[0] for c in UTF8_CASES])
def test_cli_takes_non_utf8_paths(good, tmp_path, row, args):
    a = args(good, tmp_path)
    r = run_cli(a)
    err = r.stderr.decode("utf-8", "backslashreplace")
    assert r.returncode == 0, f"{row}: exit status {r.returncode}\n{err}"
    # Every output named with the non-UTF-8 bytes exists under exactly that name.
    for x in a:
        if isinstance(x, bytes) and NON_UTF8 in x and x.startswith(os.fsencode(str(tmp_path))):
            assert os.path.exists(x), x


# --------------------------------------------------------------------------------------------------
# No person detected, mismatched frame counts: what the user sees.

def test_detect_on_frames_without_a_person_then_capture_says_so(good, tmp_path):
    movenet_dir()
    frames = _grey_frames(tmp_path)
    r = run_cli(["detect", frames, "--out", str(tmp_path / "kp")])
    assert r.returncode == 0, r.stderr.decode()
    assert "no person detected in 2 of 2 frames" in r.stderr.decode(), r.stderr.decode()
    files = sorted((tmp_path / "kp").glob("*_keypoints.json"))
    assert len(files) == 2
    for f in files:  # COCO-18: one person whose 18 keypoints all are 0, 0, 0 (never NaN)
        people = json.loads(f.read_text())["people"]
        assert len(people) == 1 and people[0]["pose_keypoints_2d"] == [0.0] * 54
    cli_fails(_capture_args(good, tmp_path, frames, str(tmp_path / "kp")),
              f"{frames}: no frame has a person with at least 2 keypoints", "(2D keypoints from openpose:")


@pytest.mark.parametrize("drop", ["keypoints", "frames"])
def test_capture_with_mismatched_frame_counts_warns_and_uses_the_shorter(good, tmp_path, drop):
    frames = _copy(good.frames, tmp_path, "frames")
    kp = _copy(good.openpose, tmp_path, "kp")
    victims = sorted(pathlib.Path(kp if drop == "keypoints" else frames).iterdir())[2:]
    for f in victims:
        f.unlink()
    r = run_cli(_capture_args(good, tmp_path, frames, kp))
    err = r.stderr.decode()
    assert r.returncode == 0, err
    want = (f"{frames} has 4 frames, {kp} has 2 keypoint files; pairing them in order" if drop == "keypoints" else
            f"{frames} has 2 frames, {kp} has 4 keypoint files; pairing them in order")
    assert f"[smplcap warning] {want}" in err, err
    assert smplcap.io.read_capture_result(str(tmp_path / "out" / "result.h5")).num_frames == 2


def test_fuse_of_different_frame_counts_warns_and_uses_the_shared_frames(good, tmp_path):
    short = _copy(good.result, tmp_path, "short.h5")
    with h5py.File(short, "a") as f:
        for k in list(f.keys()):
            if isinstance(f[k], h5py.Dataset) and f[k].ndim >= 1 and f[k].shape[0] == 10:
                _replace(f, k, f[k][:6])
    r = run_cli(["fuse", good.result, short, "--out", str(tmp_path / "f.h5")])
    err = r.stderr.decode()
    assert r.returncode == 0, err
    want = (f"[smplcap warning] fuse: the results have different frame counts ({good.result}: 10, {short}: 6); "
            "fusing only the 6 frames they share (reference frames 0..5)")
    assert want in err, err
    assert smplcap.io.read_capture_result(str(tmp_path / "f.h5")).num_frames == 6


# --------------------------------------------------------------------------------------------------
# Gaps closed after the matrix was written (docs/bad_input.md keeps their numbers).

def test_non_utf8_bytes_in_a_message_reach_python_escaped(tmp_path):
    """GAP-13: a message that quotes bytes which are not UTF-8 used to arrive as an empty str(e)."""
    p = tmp_path / "x.bvh"
    p.write_bytes(b"\xff garbage\n")
    with pytest.raises(smplcap.FormatError) as e:
        smplcap.io.read_bvh(str(p))
    msg = str(e.value)
    assert str(p) in msg and "HIERARCHY" in msg and "\\xff" in msg, msg


def test_overlay_on_a_shorter_video_warns(good, tmp_path):
    """GAP-9: the result has 10 frames, the frame folder 4: the overlay says which are missing."""
    logs = []
    smplcap.set_log_sink(lambda level, msg: logs.append(msg))
    try:
        body64 = smplcap.SMPL(good.model["h5"], dtype="float64")
        smplcap.mocap.write_overlay_video(body64, good.result, good.frames, str(tmp_path / "o.mp4"), side_view=False)
    finally:
        smplcap.set_log_sink(None)
    hits = [m for m in logs if "has no frame 4 and 5 more of the result's 10 frames" in m]
    assert len(hits) == 1 and good.frames in hits[0], logs


def test_a_folder_given_as_a_checkpoint_is_named_as_one(tmp_path):
    """GAP-14: a folder used to give libtorch's 'failed finding central directory'."""
    with pytest.raises(smplcap.IoError, match="is a folder, expected a checkpoint file"):
        smplcap.Hmr.load(tmp_path)


@pytest.mark.parametrize("bbox, what", [([1, 2], "bbox of 2 values"), ("wide", "bbox of 1 values"),
                                        ([0, 0, -5, 10], "width and height >= 0")])
def test_coco_bbox_must_be_x_y_width_height(good, tmp_path, bbox, what):
    """GAP-14: COCO 'bbox: [1, 2]' used to be accepted (and the person's box taken as none)."""
    j = json.loads(pathlib.Path(good.sets["coco"]).read_text())
    j["annotations"][1]["bbox"] = bbox
    p = tmp_path / "person_keypoints.json"
    p.write_text(json.dumps(j))
    with pytest.raises(smplcap.FormatError, match=f"annotation 1 .*{what}"):
        smplcap.data.read_annotations(str(p), format="coco")


def test_movenet_weights_that_are_not_finite_name_the_model(tmp_path):
    """GAP-14: NaN float16 weights used to fail only at the output (`…_keypoints.json: OpenPose people
    must be finite`); loading now names the model file and the weight."""
    src = pathlib.Path(movenet_dir())
    manifest = json.loads((src / "movenet-lightning.json").read_text())
    (tmp_path / "movenet-lightning.json").write_text(json.dumps(manifest))
    data = bytearray((src / "movenet-lightning.bin").read_bytes())
    size = {"float32": 4, "int32": 4, "bool": 1, "float16": 2, "uint8": 1, "uint16": 2}
    offset = 0
    for w in manifest["weightsManifest"][0]["weights"]:  # one shard: offsets are the running sum
        dtype = w.get("quantization", {}).get("dtype", w["dtype"])
        n = int(np.prod(w["shape"])) if w["shape"] else 1
        if dtype == "float16":
            data[offset:offset + 2] = b"\x00\x7e"  # float16 NaN
            name = w["name"]
            break
        offset += n * size[dtype]
    (tmp_path / "movenet-lightning.bin").write_bytes(bytes(data))
    with pytest.raises(smplcap.FormatError, match=r"movenet-lightning\.json: weight '" + re.escape(name) +
                       r"' .* holds 1 non-finite value; the model file is damaged"):
        smplcap.keypoints.MoveNet("lightning", models_dir=tmp_path)
