# SPDX-License-Identifier: BSD-3-Clause
"""Writes pickles with real numpy/scipy (and an emulated chumpy) for the C++ unpickler tests.

Usage: make_pickles.py OUT_DIR. Writes model_p{2,4,5}.pkl, the same arrays as expected.npz,
np_fortran.npy, np_bigendian.npy, np_strings.npz and evil_*.pkl.
"""
import os
import pickle
import sys
import types

import numpy as np
import scipy.sparse

out = sys.argv[1]

# Emulate chumpy: pickle records the global `chumpy.ch Ch` and a state dict.
chumpy = types.ModuleType("chumpy")
chumpy_ch = types.ModuleType("chumpy.ch")


class Ch(object):
    def __init__(self, x):
        self.__dict__.update({"x": np.asarray(x), "_dirty_vars": set(), "_itr": None,
                              "_make_dense": False, "_make_sparse": False, "_depends_on_deps": {}})


Ch.__module__ = "chumpy.ch"
chumpy_ch.Ch = Ch
chumpy.ch = chumpy_ch
sys.modules["chumpy"] = chumpy
sys.modules["chumpy.ch"] = chumpy_ch

rng = np.random.default_rng(0)
v_template = rng.standard_normal((20, 3))
shapedirs = rng.standard_normal((20, 3, 4))
weights = rng.random((20, 5)).astype(np.float32)
jreg = np.zeros((5, 20))
jreg[rng.integers(0, 5, 30), rng.integers(0, 20, 30)] = rng.random(30)
kintree = np.array([[4294967295, 0, 1, 1, 2], [0, 1, 2, 3, 4]], dtype=np.uint32)
f = rng.integers(0, 20, (7, 3)).astype(np.uint32)
posedirs_f = np.asfortranarray(rng.standard_normal((20, 3, 6)))
i64 = np.arange(-3, 3, dtype=np.int64).reshape(2, 3)
b1 = np.array([True, False, True])
u8 = np.array([0, 200, 255], dtype=np.uint8)
i16be = np.array([-2, 300], dtype=">i2")

model = {
    "v_template": Ch(v_template),
    "shapedirs": Ch(shapedirs),
    "weights": weights,
    "J_regressor": scipy.sparse.csc_matrix(jreg),
    "J_regressor_csr": scipy.sparse.csr_matrix(jreg),
    "kintree_table": kintree,
    "f": f,
    "posedirs": posedirs_f,
    "i64": i64,
    "b1": b1,
    "u8": u8,
    "i16be": i16be,
    "scalar": np.float64(2.5),
    "bs_style": "lbs",
    "bs_type": "lrotmin",
    "names": np.array(["pelvis", "left_hip"]),
    "nested": {"a": [1, 2.0, None, True, (1, 2, 3, 4)], "big": 2 ** 70, "neg": -2 ** 40},
}
for proto in (2, 4, 5):
    with open(os.path.join(out, "model_p%d.pkl" % proto), "wb") as fh:
        pickle.dump(model, fh, protocol=proto)

np.savez(os.path.join(out, "expected.npz"), v_template=v_template, shapedirs=shapedirs, weights=weights,
         J_regressor=jreg, J_regressor_csr=jreg, kintree_table=kintree.astype(np.int64), f=f.astype(np.int64),
         posedirs=np.ascontiguousarray(posedirs_f), i64=i64, b1=b1, u8=u8, i16be=i16be.astype("<i2"),
         scalar=np.float64(2.5))

np.save(os.path.join(out, "np_fortran.npy"), np.asfortranarray(np.arange(24, dtype=np.float32).reshape(2, 3, 4)))
np.save(os.path.join(out, "np_bigendian.npy"), np.arange(6, dtype=">f8").reshape(2, 3))
np.savez(os.path.join(out, "np_strings.npz"), u=np.array([["ab", "c"], ["", "héllo"]]),
         s=np.array([b"x", b"yz"]), uf=np.asfortranarray(np.array([["a", "b", "c"], ["d", "e", "f"]])))


class Evil(object):
    def __reduce__(self):
        return (os.system, ("echo PWNED",))


with open(os.path.join(out, "evil_system.pkl"), "wb") as fh:
    pickle.dump({"v_template": Evil()}, fh, protocol=2)
with open(os.path.join(out, "evil_system_p4.pkl"), "wb") as fh:
    pickle.dump(Evil(), fh, protocol=4)


class EvalEvil(object):
    def __reduce__(self):
        import builtins
        return (builtins.eval, ("1+1",))


with open(os.path.join(out, "evil_eval_p4.pkl"), "wb") as fh:
    pickle.dump(EvalEvil(), fh, protocol=4)
