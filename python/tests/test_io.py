# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.io against numpy / h5py / scipy reading the same files."""
import os
import pickle
import sys
import types

import numpy as np
import pytest
import torch

_io = pytest.importorskip("smplcap._smplcap").io

DATA = os.environ.get("SMPLCAP_SHARED_DATA",
                      os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))


def _data(rel):
    p = os.path.join(DATA, rel)
    if not os.path.exists(p):
        pytest.skip("no shared data: " + rel)
    return p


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
