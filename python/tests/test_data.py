# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.data against the real sample files, read independently with h5py / scipy / json."""
import json
import os
import shutil
import subprocess

import numpy as np
import pytest
import torch

from conftest import sample_file
import smplcap
import smplcap.data as D


def shared(rel):
    return sample_file(rel)


@pytest.fixture(scope="module")
def lsp_ext_mat(tmp_path_factory):
    """An LSP-extended label file in lspet's format, written by scipy (not smplcap): MATLAB 5.0,
    compressed, 'joints' double 14 x 3 x N (x, y, 1 = visible), invisible joints at junk (negative)
    coordinates as in the real file. The real, research-only file is checked too where
    SMPLCAP_EXTERNAL_DATA holds it (test_lsp_ext_real_file_when_present)."""
    sio = pytest.importorskip("scipy.io")
    rng = np.random.default_rng(3)
    n = 500
    joints = np.empty((14, 3, n))
    joints[:, :2] = rng.uniform(0, 300, (14, 2, n))
    joints[:, 2] = rng.random((14, n)) > 0.15
    joints[:, 0][joints[:, 2] == 0] *= -1
    path = tmp_path_factory.mktemp("lsp_ext") / "joints.mat"
    sio.savemat(str(path), {"joints": joints}, do_compression=True, format="5")
    return str(path)


def _check_lsp_ext(path, n):
    sio = pytest.importorskip("scipy.io")
    ref = sio.loadmat(path)["joints"]  # 14 x 3 x N, 1 = visible
    assert ref.shape == (14, 3, n)
    ds = D.LSP(path)
    assert len(ds) == n
    kp = ds.annotations.keypoints2d.numpy()
    np.testing.assert_allclose(kp[:, :14, :2], ref[:, :2, :].transpose(2, 0, 1), atol=1e-3)
    np.testing.assert_array_equal(kp[:, :14, 2], ref[:, 2, :].T)
    assert kp[:, 14:].sum() == 0
    a = ds.annotation(7)
    assert a["keypoints2d"].shape == (19, 3)
    assert a["image_path"].endswith("images/im00008.jpg")
    assert not a["has_3d"] and "pose" not in a
    return ds


def test_lsp_ext_matches_scipy(lsp_ext_mat):
    _check_lsp_ext(lsp_ext_mat, 500)


def test_lsp_ext_real_file_when_present():
    # The real lspet joints.mat (MATLAB-written, 10000 people) is not shipped (its licence); CI
    # checks the scipy-written file above. Run where SMPLCAP_EXTERNAL_DATA holds it, else no-op.
    from conftest import EXTERNAL_DATA, SAMPLES
    for base in (SAMPLES, EXTERNAL_DATA):
        p = base / "lsp_ext" / "joints.mat"
        if p.exists():
            ds = _check_lsp_ext(str(p), 10000)
            assert ds.annotations.keypoints2d.numpy()[:, :14, 2].sum() == 123213
            return


def test_lsp_polarity_roundtrip(tmp_path, lsp_ext_mat):
    ds = D.LSP(lsp_ext_mat)
    sio = pytest.importorskip("scipy.io")
    D._C.write_lsp(ds.annotations, str(tmp_path / "joints.mat"), extended=False)
    ref = sio.loadmat(str(tmp_path / "joints.mat"))["joints"]  # 3 x 14 x N, 0 = visible
    assert ref.shape == (3, 14, 500)
    np.testing.assert_array_equal(ref[2].T, 1 - ds.annotations.keypoints2d.numpy()[:, :14, 2])
    back = D.LSP(str(tmp_path))
    np.testing.assert_allclose(back.annotations.keypoints2d.numpy(), ds.annotations.keypoints2d.numpy(), atol=1e-4)


def test_mpii_h5_matches_h5py():
    h5py = pytest.importorskip("h5py")
    with h5py.File(shared("mpii/valid.h5"), "r") as f:
        part, center, scale = f["part"][:], f["center"][:], f["scale"][:]
        names = [n.decode() for n in f["imgname"][:]]
    ds = D.MPII(shared("mpii/valid.h5"))
    assert len(ds) == 2958
    lsp_from_mpii = [0, 1, 2, 3, 4, 5, 10, 11, 12, 13, 14, 15, 8, 9]
    kp = ds.annotations.keypoints2d.numpy()
    np.testing.assert_allclose(kp[:, :14, :2], part[:, lsp_from_mpii], atol=1e-3)
    np.testing.assert_array_equal(kp[:, :14, 2], (part[:, lsp_from_mpii] != 0).any(-1))
    np.testing.assert_allclose(ds.annotations.center.numpy(), center, atol=1e-3)
    np.testing.assert_allclose(ds.annotations.scale.numpy(), scale, rtol=1e-6)
    assert [os.path.basename(p) for p in ds.annotations.image_paths] == names


def test_coco_matches_json():
    path = shared("coco/test_coco.json")
    ref = json.load(open(path))
    ds = D.COCO(path)
    assert len(ds) == 14
    assert len(set(ds.annotations.image_paths)) == 4
    body = [16, 14, 12, 11, 13, 15, 10, 8, 6, 5, 7, 9]
    for i, a in enumerate(ref["annotations"]):
        k = np.array(a["keypoints"], dtype=np.float32).reshape(17, 3)
        got = ds.annotation(i)["keypoints2d"]
        lab = k[:, 2] > 0
        np.testing.assert_array_equal(got[:12, 2], lab[body])
        np.testing.assert_allclose(got[:12, :2], k[body, :2] * lab[body, None])
        np.testing.assert_allclose(got[14:, :2], k[:5, :2] * lab[:5, None])
        assert got[12:14].sum() == 0


def test_spin_npz_h36m():
    path = shared("h36m/test_h36m.npz")
    ref = np.load(path)
    ds = D.H36M(path)
    assert len(ds) == 4
    a = ds.annotation(1)
    assert a["has_3d"] and a["has_smpl"]
    np.testing.assert_allclose(a["pose"], ref["pose"][1], atol=1e-5)
    np.testing.assert_allclose(a["betas"], ref["shape"][1], atol=1e-5)
    np.testing.assert_allclose(a["keypoints3d"][:14], ref["S"][1, :14], atol=1e-5)
    np.testing.assert_allclose(a["keypoints2d"][14:], ref["part"][1, 19:24], atol=1e-3)
    assert a["image_path"].endswith(str(ref["imgname"][1]))


def _write_images(ann, root):
    # Random images as binary PPM under the names the annotations give: OpenCV decodes by content,
    # so no image library is needed on the Python side.
    os.makedirs(root, exist_ok=True)
    rng = np.random.default_rng(0)
    for p in set(ann.image_paths):
        full = os.path.join(root, p)
        os.makedirs(os.path.dirname(full), exist_ok=True)
        img = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
        with open(full, "wb") as f:  # binary PPM (P6): OpenCV reads it whatever the extension
            f.write(b"P6\n160 120\n255\n" + img.tobytes())


def test_samples_and_mixed_loader(tmp_path):
    path = shared("coco/test_coco.json")
    ds = D.COCO(path, image_root=str(tmp_path), min_keypoints=1)
    _write_images(ds.annotations, str(tmp_path))
    s = ds[0]
    assert s["image"].shape == (3, 224, 224)
    assert s["keypoints2d"].shape == (19, 3)
    vis = s["keypoints2d"][:, 2] > 0
    assert vis.any() and s["keypoints2d"][vis, :2].abs().max() <= 1.5
    assert isinstance(ds, torch.utils.data.Dataset)
    mocap_path = tmp_path / "mocap.npz"
    np.savez(mocap_path, poses=np.random.randn(30, 156), betas=np.random.randn(16))
    mocap = D.Mocap(mocap_path)
    assert len(mocap) == 30 and mocap[0]["pose"].shape == (72,) and mocap[0]["betas"].shape == (10,)
    mixed = D.Mixed([ds, ds], [1, 1], [mocap], batch_size=4, num_workers=2, seed=3)
    b = next(iter(mixed))
    assert b["images"].shape == (4, 3, 224, 224) and b["mocap_pose"].shape == (12, 72)
    again = D.Mixed([ds, ds], [1, 1], [mocap], batch_size=4, num_workers=0, seed=3)
    assert torch.equal(again[0]["images"], b["images"])


def test_mixed_loader_warns_once_per_bad_image(tmp_path):
    # skip_bad: a broken image is skipped every time it is drawn, and warned about once (issue 32:
    # the same warning was printed again and again within one call).
    path = shared("coco/test_coco.json")
    ds = D.COCO(path, image_root=str(tmp_path), min_keypoints=1)
    _write_images(ds.annotations, str(tmp_path))
    paths = sorted(set(ds.annotations.image_paths))
    (tmp_path / paths[0]).write_bytes(b"not an image")
    messages = []
    smplcap.set_log_sink(lambda level, m: messages.append(m))
    try:
        mixed = D.Mixed([ds], batch_size=8, num_workers=0, seed=1, skip_bad=True, crop_size=64, augment=False)
        for b in range(6):
            assert mixed[b]["images"].shape == (8, 3, 64, 64)
    finally:
        smplcap.set_log_sink(None)
    bad = [m for m in messages if paths[0] in m]
    assert len(bad) == 1 and "skipped" in bad[0], messages


def _struct_array(rows, fields):
    arr = np.zeros((1, len(rows)), dtype=[(f, object) for f in fields])
    for i, r in enumerate(rows):
        for f in fields:
            arr[0, i][f] = r[f]
    return arr


def test_mpii_official_mat_layout(tmp_path):
    """A RELEASE struct written by scipy in the official layout, with the known quirks."""
    sio = pytest.importorskip("scipy.io")
    pfields = ["x", "y", "id", "is_visible"]
    p1 = _struct_array([{"x": 10.0, "y": 20.0, "id": 0, "is_visible": "1"},
                        {"x": 30.0, "y": 40.0, "id": 9, "is_visible": np.zeros((0, 0))},
                        {"x": 50.0, "y": 60.0, "id": 15, "is_visible": 1}], pfields)
    rfields = ["x1", "y1", "x2", "y2", "scale", "objpos", "annopoints"]
    person = {"x1": 0, "y1": 0, "x2": 5, "y2": 5, "scale": 2.5, "objpos": {"x": 100.0, "y": 200.0},
              "annopoints": {"point": p1}}
    no_points = dict(person, annopoints=np.zeros((0, 0)))
    annolist = _struct_array([
        {"image": {"name": "a.jpg"}, "annorect": _struct_array([person, no_points], rfields)},
        {"image": {"name": "b.jpg"}, "annorect": _struct_array([person], rfields)},
        {"image": {"name": "test.jpg"}, "annorect": _struct_array([person], rfields)},
    ], ["image", "annorect"])
    release = {"annolist": annolist, "img_train": np.array([[1, 1, 0]])}
    path = tmp_path / "mpii_human_pose_v1_u12_1.mat"
    sio.savemat(path, {"RELEASE": release})
    ds = D.MPII(str(path))
    assert len(ds) == 2  # the person without points and the test image are left out
    a = ds.annotation(0)
    assert a["image_path"].endswith("images/a.jpg")
    np.testing.assert_allclose(a["keypoints2d"][0], [10, 20, 1])   # MPII 0 = R ankle → LSP 0
    np.testing.assert_allclose(a["keypoints2d"][13], [30, 40, 1])  # head top (empty is_visible still annotated)
    np.testing.assert_allclose(a["keypoints2d"][11], [50, 60, 1])  # MPII 15 = L wrist → LSP 11
    assert a["keypoints2d"][1].sum() == 0
    assert a["center"] == (100.0, 200.0) and a["scale"] == 2.5
    assert len(D.MPII(str(path), include_test=True)) == 3


def test_mpi_inf_3dhp_annot_mat(tmp_path):
    sio = pytest.importorskip("scipy.io")
    n, ncam = 25, 2
    rng = np.random.default_rng(1)
    a2 = np.empty((ncam, 1), dtype=object)
    a3 = np.empty((ncam, 1), dtype=object)
    for c in range(ncam):
        a2[c, 0] = rng.uniform(0, 2048, (n, 56))
        a3[c, 0] = rng.uniform(-1000, 1000, (n, 84))
    sio.savemat(tmp_path / "annot.mat", {"annot2": a2, "annot3": a3, "frames": np.arange(n)[:, None]})
    ds = D.MPIINF3DHP(str(tmp_path / "annot.mat"), frame_step=10)
    assert len(ds) == 2 * 3
    a = ds.annotation(4)  # camera 1, frame 10
    j28 = a2[1, 0][10].reshape(28, 2)
    lsp_from_3dhp = [25, 24, 23, 18, 19, 20, 16, 15, 14, 9, 10, 11, 5, 7]
    np.testing.assert_allclose(a["keypoints2d"][:14, :2], j28[lsp_from_3dhp], rtol=1e-5)
    np.testing.assert_allclose(a["keypoints3d"][:14, :3], a3[1, 0][10].reshape(28, 3)[lsp_from_3dhp] / 1000, atol=1e-5)
    assert a["image_path"].endswith("imageFrames/video_1/frame_000011.jpg")
    # No camera.calibration: intrinsics unknown (zeros), or an error when they are required.
    assert "intrinsics" not in a and ds.annotations.intrinsics.abs().sum() == 0
    with pytest.raises(OSError, match="camera.calibration"):
        D.MPIINF3DHP(str(tmp_path / "annot.mat"), require_calibration=True)
    # camera.calibration in the Skeletool layout: header, then 7 lines per camera.
    K = [(1497.693, 1497.103, 1024.704, 1051.394), (1495.587, 1495.248, 983.8873, 987.5902)]
    lines = ["Skeletool Camera Calibration File V1.0"]
    for c, (fx, fy, cx, cy) in enumerate(K):
        intr = [fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0, 0, 0, 0, 1]
        lines += [f"name          {c}", "  sensor      10 10", "  size        2048 2048", "  animated    0",
                  "  intrinsic   " + " ".join(map(str, intr)) + " ",
                  "  extrinsic   1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 ", "  radial      0"]
    (tmp_path / "camera.calibration").write_text("\n".join(lines) + "\n")
    ds = D.MPIINF3DHP(str(tmp_path / "annot.mat"), frame_step=10, require_calibration=True)
    np.testing.assert_allclose(ds.annotations.intrinsics.numpy(), np.repeat(np.array(K), 3, axis=0), rtol=1e-6)
    assert ds.annotation(4)["intrinsics"] == pytest.approx(K[1])
    cams = D.read_mpi_inf_3dhp_calibration(str(tmp_path / "camera.calibration"))
    assert [c["name"] for c in cams] == ["0", "1"] and float(cams[1]["intrinsic"][1, 2]) == pytest.approx(K[1][3])


def _cli():
    bindir = os.environ.get("SMPLCAP_BIN", "")
    here = os.path.dirname(D.__file__)
    candidates = [os.path.join(bindir, "smplcap"), os.path.join(bindir, "..", "bin", "smplcap"),
                  os.path.join(here, "..", "..", "bin", "smplcap"), shutil.which("smplcap")]
    exe = next((c for c in candidates if c and os.path.isfile(c)), None)
    if exe is None:
        pytest.skip("smplcap CLI not built")
    return exe


def test_make_synthetic_data_cli(tmp_path):
    exe = _cli()
    out = subprocess.run([exe, "make-synthetic-data", "--out", str(tmp_path / "coco"), "--format", "coco",
                          "--count", "2", "--width", "128", "--height", "128", "--focal", "240"],
                         capture_output=True, text=True, check=True).stdout.strip()
    ds = D.COCO(out, check_images=True)
    assert len(ds) == 2 and ds[0]["image"].shape == (3, 224, 224)


def test_ipi_synthetic_set_round_trips(tmp_path):
    """`make-synthetic-data --format ipi` → IPI(root): labels equal the generator's ground truth, and the 2D
    labels are the 3D ones projected with the K of subject.json (computed here with numpy)."""
    exe = _cli()
    root = subprocess.run([exe, "make-synthetic-data", "--out", str(tmp_path / "ipi"), "--format", "ipi", "--count", "3",
                           "--sequences", "2", "--width", "128", "--height", "128", "--focal", "240", "--seed", "5"],
                          capture_output=True, text=True, check=True).stdout.strip()
    ds = D.IPI(root, check_images=True)
    assert len(ds) == 2 * 2 * 3
    gt = np.load(os.path.join(root, "ground_truth.npz"))
    a = ds.annotations
    np.testing.assert_allclose(a.keypoints3d.numpy(), gt["keypoints3d"], atol=1e-4)
    np.testing.assert_allclose(a.keypoints2d.numpy(), gt["keypoints2d"], atol=1e-2)
    for seq in (0, 1):
        subject = json.load(open(os.path.join(root, f"subject{seq + 1:02d}", "subject.json")))
        for c, cam in enumerate(subject["cameras"]):
            K = np.array(cam["K"])
            rows = slice((2 * seq + c) * 3, (2 * seq + c + 1) * 3)
            X = a.keypoints3d.numpy()[rows, :14, :3]
            uv = X @ K.T
            uv = uv[..., :2] / uv[..., 2:]
            vis = a.keypoints2d.numpy()[rows, :14, 2] > 0
            assert vis.sum() > 0.8 * vis.size
            np.testing.assert_allclose(a.keypoints2d.numpy()[rows, :14, :2][vis], uv[vis], atol=1e-2)
            np.testing.assert_allclose(a.height.numpy()[rows], subject["height_m"], rtol=1e-6)
            np.testing.assert_allclose(a.intrinsics.numpy()[rows], [[K[0, 0], K[1, 1], K[0, 2], K[1, 2]]] * 3)
    item = ds.annotation(0)
    assert item["has_3d"] and item["has_height"] and not item["has_smpl"]
    assert item["image_path"].endswith("subject01/frames/cam0/frame_000001.jpg")
    assert item["keypoints3d"][14:].sum() == 0  # no face points in a mocap skeleton
    s = ds[0]
    assert s["image"].shape == (3, 224, 224) and s["has_height"]
    assert len(D.IPI(root, frame_step=2)) == 2 * 2 * 2
    assert next(iter(ds))["keypoints2d"].shape == (19, 3)
    bvh = pytest.importorskip("smplcap._smplcap").io.read_bvh(os.path.join(root, "subject01", "motion.bvh"))
    assert bvh["names"][:3] == ["Hip", "LThigh", "LShin"] and bvh["num_frames"] == 3
    with pytest.raises(ValueError, match="height_m"):
        bad = tmp_path / "bad" / "seq"
        shutil.copytree(os.path.join(root, "subject01"), bad)
        (bad / "subject.json").write_text(json.dumps({"cameras": subject["cameras"]}))
        D.IPI(str(bad))
