# SPDX-License-Identifier: BSD-3-Clause
"""docs/notebooks/smplcap_tour.ipynb runs from top to bottom (Debian's python3-nbclient + ipykernel)."""
import os
import pathlib

import pytest

nbformat = pytest.importorskip("nbformat", reason="python3-nbformat is not installed (./dev.sh deps)")
nbclient = pytest.importorskip("nbclient", reason="python3-nbclient is not installed (./dev.sh deps)")
pytest.importorskip("ipykernel", reason="python3-ipykernel is not installed (./dev.sh deps)")

NOTEBOOK = pathlib.Path(__file__).resolve().parents[2] / "docs" / "notebooks" / "smplcap_tour.ipynb"


def test_tour_notebook_executes(tmp_path, monkeypatch):
    import smplcap
    # The kernel runs in tmp_path: give it the package this test imports, as an absolute path.
    here = str(pathlib.Path(smplcap.__file__).resolve().parents[1])
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([here] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    # The tour's scratch folder goes under TMPDIR and must be gone afterwards (issue 32: each run
    # left a new folder with a 40 MB model behind).
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmpdir))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if "image/png" in o.get("data", {})]
    assert len(images) == 2  # the posed body and the prediction drawn over it
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert "Prediction(theta=(1, 85)" in text
    assert list(tmpdir.rglob("*.h5")) == [] and list(tmpdir.rglob("*.png")) == [], list(tmpdir.rglob("*"))
