# SPDX-License-Identifier: BSD-3-Clause
"""Writes joints.mat here: an LSP-extended-format label file made by scipy (not by smplcap), so the
tests can check smplcap's reader against values they compute from the formula below without the
research-only LSP-extended file (tests/samples/SOURCES.md). Format as lspet's joints.mat: a MATLAB
5.0 (compressed) matrix 'joints', double, 14 x 3 x N (x, y, 1 = visible). Invisible joints carry
negative x, as in the real file. Run: /usr/bin/python3 tests/samples/lsp_ext_format/make_joints.py"""
import pathlib

import numpy as np
import scipy.io

N = 40


def joints(n=N):
    j = np.arange(14).reshape(14, 1)
    i = np.arange(n).reshape(1, n)
    vis = ((3 * j + i) % 7 != 0).astype(np.float64)
    x = 20 + 8.5 * j + 0.75 * i
    y = 150 - 6.25 * j + 0.5 * i
    x = np.where(vis > 0, x, -x)
    return np.stack([x, y, vis], axis=1)  # 14 x 3 x N


if __name__ == "__main__":
    scipy.io.savemat(pathlib.Path(__file__).with_name("joints.mat"), {"joints": joints()}, do_compression=True,
                     format="5")
