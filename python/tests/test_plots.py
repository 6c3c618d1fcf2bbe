# SPDX-License-Identifier: BSD-3-Clause
"""render's plots (issue 32): the legend stays inside the frame however long its labels, and a
log-scale panel spanning less than a decade still has labelled y ticks."""
import torch

import smplcap

W, H = 400, 300
RIGHT = W - 15      # the frame's right edge (render/plot.cpp: the panel's right margin is 15 px)
LEFT = 70           # the frame's left edge (the y labels are left of it)
GRID = 225          # the grid lines' grey


def test_long_legend_labels_stay_inside_the_frame():
    x = torch.arange(20, dtype=torch.float64)
    img = smplcap.render.plot_curves(x, [x, 2 * x], ["a rather long label for the first curve", "second"],
                                     width=W, height=H)
    margin = img[:, RIGHT + 4:, :]  # (the curves' 2 px antialiased ends may touch the frame)
    assert (margin == 255).all(), "something was drawn right of the frame (the legend ran out of it)"
    # The legend is drawn (dark text) inside the frame's top rows.
    assert (img[30:80, LEFT:RIGHT].int().sum(-1) < 200).any()


def grid_rows(img):
    """Rows of the panel that are horizontal grid lines (most pixels the grid grey)."""
    inner = img[:, LEFT + 1:RIGHT - 1, 0]
    return [i for i in range(img.shape[0]) if (inner[i] == GRID).float().mean() > 0.5]


def test_log_panel_under_a_decade_has_tick_labels():
    x = list(range(30))
    y = [2.0 + i / 29 for i in range(30)]  # 2 .. 3: no whole or half decade inside
    img = smplcap.render.plot_series([("loss", x, y)], log_y=True, width=W, height=H)
    rows = grid_rows(img)
    assert len(rows) >= 2, rows
    for row in rows:  # each tick has a label left of the frame
        assert (img[row - 6:row + 6, 3:LEFT - 2].int().sum(-1) < 300).any(), row
    # A panel over several decades keeps its decade ticks.
    wide = smplcap.render.plot_series([("loss", x, [10.0 ** (-i / 5) for i in x])], log_y=True, width=W, height=H)
    assert len(grid_rows(wide)) >= 4
