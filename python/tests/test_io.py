# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.io against numpy / h5py / scipy reading the same files."""
import os
import pickle
import sys
import types

import numpy as np
import pytest
import torch

from conftest import sample_file

_native = pytest.importorskip("smplcap._smplcap")
_io = _native.io
_body = _native  # body/ is bound at the top level


def _data(rel):
    return sample_file(rel)


def _install_fake_chumpy():
    """chumpy is not installable here: a module `chumpy.ch` with class Ch keeps the pickle global."""
    if "chumpy.ch" in sys.modules:
        return sys.modules["chumpy.ch"].Ch
    ch = types.ModuleType("chumpy.ch")

    class Ch(object):
        def __init__(self, x=None):
            self.__dict__.update({"x": x, "_dirty_vars": set(), "_itr": None, "_make_dense": False,
                                  "_make_sparse": False, "_depends_on_deps": {}})

    Ch.__module__ = "chumpy.ch"
    Ch.__qualname__ = "Ch"
    ch.Ch = Ch
    pkg = types.ModuleType("chumpy")
    pkg.ch = ch
    sys.modules["chumpy"] = pkg
    sys.modules["chumpy.ch"] = ch
    return Ch


def test_read_npz_matches_numpy():
    p = _data("h36m/test_h36m.npz")
    ours = _io.read_npz(p)
    ref = np.load(p)
    assert set(ours) == set(ref.files)
    for k in ref.files:
        if ref[k].dtype.kind == "U":
            assert ours[k] == list(ref[k].ravel())
        else:
            np.testing.assert_array_equal(ours[k].numpy(), ref[k])
    arrays = _io.read_array_dict(p)
    assert "imgname" not in arrays and arrays["part"].shape == (4, 24, 3)


def test_read_h5_matches_h5py():
    h5py = pytest.importorskip("h5py")
    p = _data("mpii/valid.h5")
    ours = _io.read_array_dict(p)
    with h5py.File(p, "r") as f:
        for k in ("center", "scale", "part", "visible"):
            np.testing.assert_array_equal(ours[k].numpy(), f[k][()])
    assert "imgname" not in ours


# The official SMPL files name the deprecated `scipy.sparse.csc` module; scipy warns on load.
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_pickle_written_by_us_loads_in_python(tmp_path):
    scipy_sparse = pytest.importorskip("scipy.sparse")
    Ch = _install_fake_chumpy()
    arrays = {"v_template": torch.randn(6, 3, dtype=torch.float64),
              "J_regressor": (torch.rand(2, 6, dtype=torch.float64) > 0.5).double(),
              "f": torch.arange(6, dtype=torch.int32).reshape(2, 3),
              "weights": torch.rand(6, 2)}
    p = str(tmp_path / "m.pkl")
    _io.write_array_dict(p, arrays)
    with open(p, "rb") as fh:
        d = pickle.load(fh, encoding="latin1")
    assert isinstance(d["v_template"], Ch)
    np.testing.assert_array_equal(d["v_template"].x, arrays["v_template"].numpy())
    assert isinstance(d["weights"], Ch)
    assert d["v_template"]._dirty_vars == set() and d["v_template"]._itr is None
    assert scipy_sparse.issparse(d["J_regressor"]) and d["J_regressor"].format == "csc"
    np.testing.assert_array_equal(d["J_regressor"].toarray(), arrays["J_regressor"].numpy())
    assert d["f"].dtype == np.int32
    assert d["bs_style"] == "lbs" and d["bs_type"] == "lrotmin"
    back = _io.read_array_dict(p)
    for k, v in arrays.items():
        assert torch.equal(back[k], v), k


def test_python_pickles_read_by_us(tmp_path):
    scipy_sparse = pytest.importorskip("scipy.sparse")
    Ch = _install_fake_chumpy()
    x = np.random.default_rng(1).standard_normal((5, 3))
    jr = scipy_sparse.random(3, 5, density=0.4, format="csc", random_state=0)
    obj = {"v_template": Ch(x), "J_regressor": jr, "kintree_table": np.array([[4294967295, 0], [0, 1]], np.uint32),
           "posedirs": np.asfortranarray(np.arange(24.0).reshape(2, 3, 4)), "bs_style": "lbs"}
    for proto in (2, 3, 4, 5):
        p = str(tmp_path / ("p%d.pkl" % proto))
        with open(p, "wb") as fh:
            pickle.dump(obj, fh, protocol=proto)
        d = _io.read_array_dict(p)
        np.testing.assert_array_equal(d["v_template"].numpy(), x)
        np.testing.assert_allclose(d["J_regressor"].numpy(), jr.toarray())
        assert d["kintree_table"].dtype == torch.int64 and int(d["kintree_table"][0, 0]) == 4294967295
        np.testing.assert_array_equal(d["posedirs"].numpy(), obj["posedirs"])
        assert "bs_style" not in d
        u = _io.unpickle_file(p)
        assert u["bs_style"] == "lbs"
        assert u["v_template"]["__class__"] == "chumpy.ch Ch"


def test_malicious_pickle_refused(tmp_path):
    class Evil(object):
        def __reduce__(self):
            return (os.system, ("echo PWNED > %s" % (tmp_path / "pwned"),))

    p = str(tmp_path / "evil.pkl")
    with open(p, "wb") as fh:
        pickle.dump({"v_template": Evil()}, fh, protocol=2)
    with pytest.raises(ValueError, match="refusing to load global '(posix|os) system'"):
        _io.read_array_dict(p)
    assert not (tmp_path / "pwned").exists()


def test_errors(tmp_path):
    with pytest.raises(OSError):
        _io.read_array_dict(str(tmp_path / "missing.pkl"))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="bad.npz"):
        _io.read_npz(str(bad))
    (tmp_path / "m.xyz").write_bytes(b"")
    with pytest.raises(ValueError, match="supported"):
        _io.read_array_dict(str(tmp_path / "m.xyz"))


def test_npz_and_h5_written_by_us(tmp_path):
    h5py = pytest.importorskip("h5py")
    arrays = {"a": torch.randn(3, 2, dtype=torch.float64), "b": torch.arange(4)}
    _io.write_array_dict(str(tmp_path / "m.npz"), arrays)
    z = np.load(str(tmp_path / "m.npz"))
    np.testing.assert_array_equal(z["a"], arrays["a"].numpy())
    assert str(z["bs_style"]) == "lbs"
    _io.write_array_dict(str(tmp_path / "m.h5"), arrays, compress=True)
    with h5py.File(str(tmp_path / "m.h5"), "r") as f:
        np.testing.assert_array_equal(f["b"][()], arrays["b"].numpy())


# --- BVH -----------------------------------------------------------------------------------------

def _bvh_counts(path):
    """Joint/End Site/frame counts and the motion block, read with plain string handling."""
    text = open(path, newline="").read().replace("\r\n", "\n")
    lines = [ln.split() for ln in text.split("\n")]
    joints = sum(1 for t in lines if t and t[0] in ("ROOT", "JOINT"))
    ends = sum(1 for t in lines if t[:2] == ["End", "Site"])
    frames = next(int(t[1]) for t in lines if t and t[0] == "Frames:")
    start = next(i for i, t in enumerate(lines) if t[:2] == ["Frame", "Time:"])
    frame_time = float(lines[start][2])
    motion = np.array([[float(v) for v in t] for t in lines[start + 1:] if t])
    return joints, ends, frames, frame_time, motion


@pytest.mark.parametrize("name", ["bvh_test2.bvh", "bvh_test3.bvh", "cmu_12_01_walk.bvh"])
def test_read_bvh_matches_the_text(name, tmp_path):
    p = _data("bvh/" + name)
    joints, ends, frames, frame_time, motion = _bvh_counts(p)
    b = _io.read_bvh(p)
    assert len(b["names"]) == joints and b["parents"].shape == (joints,) and b["offsets"].shape == (joints, 3)
    assert len(b["end_site_parents"]) == ends
    assert b["num_frames"] == frames and b["frame_time"] == frame_time
    assert b["motion"].shape == motion.shape == (frames, sum(len(c) for c in b["channels"]))
    np.testing.assert_array_equal(b["motion"], motion)
    assert b["names"][0] == "Hips" and b["parents"][0] == -1
    assert all(b["parents"][j] < j for j in range(joints))
    # Round trip: identical values.
    _io.write_bvh(str(tmp_path / name), b)
    back = _io.read_bvh(str(tmp_path / name))
    for k in ("names", "channels", "num_frames", "frame_time"):
        assert back[k] == b[k], k
    for k in ("parents", "offsets", "end_site_parents", "end_site_offsets", "motion"):
        np.testing.assert_array_equal(back[k], b[k])


def _rot(axis, deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    return {"X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def test_bvh_forward_kinematics_of_a_hand_built_chain(tmp_path):
    # Root with 6 channels (YXZ), child with ZXY at (0, 3, 0), End Site (0, 2, 0) on the child.
    angles_root, angles_child = [30.0, -20.0, 45.0], [10.0, 60.0, -35.0]
    b = {"names": ["Root", "Child"], "parents": [-1, 0], "offsets": [[1.0, 2.0, 3.0], [0.0, 3.0, 0.0]],
         "channels": [["Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"],
                      ["Zrotation", "Xrotation", "Yrotation"]],
         "end_site_parents": [1], "end_site_offsets": [[0.0, 2.0, 0.0]], "frame_time": 0.02,
         "motion": np.array([[5.0, 6.0, 7.0] + angles_root + angles_child])}
    R0 = _rot("Y", angles_root[0]) @ _rot("X", angles_root[1]) @ _rot("Z", angles_root[2])
    R1 = _rot("Z", angles_child[0]) @ _rot("X", angles_child[1]) @ _rot("Y", angles_child[2])
    root = np.array([1.0 + 5, 2.0 + 6, 3.0 + 7])
    child = root + R0 @ [0, 3, 0]
    end = child + R0 @ R1 @ [0, 2, 0]
    p = _body.bvh_global_positions(b)
    assert p.shape == (1, 2, 3)
    np.testing.assert_allclose(p[0], [root, child], atol=1e-12)
    np.testing.assert_allclose(_body.bvh_end_site_positions(b)[0, 0], end, atol=1e-12)
    _io.write_bvh(str(tmp_path / "chain.bvh"), b)
    np.testing.assert_allclose(_body.bvh_global_positions(_io.read_bvh(str(tmp_path / "chain.bvh"))), p)


def test_bvh_errors_name_file_and_line(tmp_path):
    good = ("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n}\n"
            "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n")
    p = tmp_path / "short.bvh"
    p.write_text(good)
    with pytest.raises(ValueError, match=r"short\.bvh:11: frame 1 has 2 values, expected 3"):
        _io.read_bvh(str(p))
    p.write_text(good.replace("Yposition", "Yspin"))
    with pytest.raises(ValueError, match=r"short\.bvh:5: .*unknown channel 'Yspin'"):
        _io.read_bvh(str(p))
    with pytest.raises(OSError):
        _io.read_bvh(str(tmp_path / "missing.bvh"))
    with pytest.raises(ValueError, match="motion"):
        _io.write_bvh(str(tmp_path / "x.bvh"), {"names": ["A"], "parents": [-1], "offsets": [[0, 0, 0]],
                                                  "channels": [["Xrotation"]], "frame_time": 0.1,
                                                  "motion": np.zeros((2, 3))})


def test_video_writer_round_trip_and_abort(tmp_path):
    # smplcap.io.VideoWriter (io/video_writer.h; its colours and frame rate are checked in
    # tests/io/video_test.cpp): the file appears under its final name only on a clean exit from the
    # with-block; an exception inside leaves nothing.
    frames = [np.full((32, 48, 3), c, np.uint8) for c in ((230, 20, 20), (20, 230, 20), (20, 20, 230))]
    with _io.VideoWriter(str(tmp_path / "v.mp4"), fps=20) as v:
        for f in frames:
            v.write(f)
        assert v.frames == 3
    written = v.path
    assert written in (str(tmp_path / "v.mp4"), str(tmp_path / "v.avi"))
    assert os.path.getsize(written) > 0
    with pytest.raises(RuntimeError, match="boom"):
        with _io.VideoWriter(str(tmp_path / "w.mp4"), fps=20) as w:
            w.write(frames[0])
            raise RuntimeError("boom")
    del w
    assert os.listdir(tmp_path) == [os.path.basename(written)]
    x = _io.VideoWriter(str(tmp_path / "x.mp4"), fps=20)
    x.write(frames[0])
    with pytest.raises(ValueError, match="frame 1 is 48 x 16"):
        x.write(np.zeros((16, 48, 3), np.uint8))
