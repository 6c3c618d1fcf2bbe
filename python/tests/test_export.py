# SPDX-License-Identifier: BSD-3-Clause
"""Export for animation tools (mocap/export.h, docs/outputs.md "Export"): glb checked by the Khronos
glTF validator and three.js's GLTFLoader (skinned vertices against an independent NumPy linear
blend skinning of the model's own arrays), the retargeting BVH (T-pose rest, Mixamo names, units,
slerp resampling) against the SMPL forward, and every file imported into Blender with its bundled
importers (one Blender run), for a synthetic capture with root motion, a 720° turn and a jump."""
import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest
import torch

smplcap = pytest.importorskip("smplcap")
from scipy.spatial.transform import Rotation, Slerp  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
NPM = pathlib.Path(os.environ.get("SMPLCAP_NPM_DIR", pathlib.Path.home() / ".cache" / "smplcap" / "npm"))
T, FPS = 48, 30.0


def turn_jump_motion():
    """48 frames at 30 fps: 1.5 m forward, 0.5 m sideways, a 720° turn about the vertical, a 35 cm jump, limbs moving."""
    t = np.arange(T) / (T - 1)
    poses = np.zeros((T, 72))
    poses[:, 1] = np.mod(4 * np.pi * t + np.pi, 2 * np.pi) - np.pi  # two full turns about y
    ph = 4 * np.pi * t
    poses[:, 3 * 16 + 2] = -0.8 + 0.5 * np.sin(ph)  # shoulders
    poses[:, 3 * 17 + 2] = 0.8 - 0.5 * np.sin(ph)
    poses[:, 3 * 18 + 1] = -0.6 * (1 + np.sin(ph))  # left elbow
    poses[:, 3 * 4 + 0] = 0.7 * (1 + np.sin(ph))  # knees
    poses[:, 3 * 5 + 0] = 0.7 * (1 + np.cos(ph))
    poses[:, 3 * 1 + 0] = -0.4 * np.sin(ph)  # hips
    poses[:, 3 * 2 + 0] = 0.4 * np.sin(ph)
    poses[:, 3 * 15 + 1] = 0.3 * np.sin(ph)  # head
    transl = np.zeros((T, 3))
    transl[:, 0] = 1.5 * t
    transl[:, 2] = 0.5 * np.sin(np.pi * t)
    transl[:, 1] = np.maximum(0, 0.35 * (1 - ((t - 0.5) / 0.2) ** 2))
    return poses, transl


@pytest.fixture(scope="module")
def capture(tmp_path_factory, synthetic_model_path):
    d = tmp_path_factory.mktemp("export")
    body = smplcap.SMPL(synthetic_model_path, dtype="float64")
    poses, transl = turn_jump_motion()
    betas = np.zeros((1, 10))
    betas[0, :3] = [0.5, -0.3, 0.2]
    r = smplcap.mocap.synthetic_result(body._native, torch.tensor(poses), torch.tensor(betas), torch.tensor(transl), fps=FPS)
    r.model = str(synthetic_model_path)
    path = d / "result.h5"
    smplcap.io.write_capture_result(str(path), r)
    w = smplcap.mocap.world_motion(body._native, str(path))
    return {"dir": d, "result": path, "body": body, "world": {k: np.asarray(v) for k, v in w.items() if hasattr(v, "shape")}}


def lbs_reference(body, betas, poses, transl):
    """Linear blend skinning of the model's own arrays in NumPy (no pose correctives): an implementation
    independent of smplcap's C++ forward. Returns (joints [T, 24, 3], vertices [T, N, 3])."""
    v_t = np.asarray(body.v_template, dtype=np.float64)
    sd = np.asarray(body.shapedirs, dtype=np.float64)[..., : betas.shape[1]]
    v = v_t + sd @ betas[0]
    J = np.asarray(body.J_regressor, dtype=np.float64) @ v
    W = np.asarray(body.lbs_weights, dtype=np.float64)
    parents = smplcap.smpl_parents()
    joints, verts = [], []
    for p, tr in zip(poses, transl):
        R = Rotation.from_rotvec(p.reshape(24, 3)).as_matrix()
        G = np.zeros((24, 3, 3))
        x = np.zeros((24, 3))
        for j in range(24):
            if parents[j] < 0:
                G[j], x[j] = R[j], J[j] + tr
            else:
                G[j] = G[parents[j]] @ R[j]
                x[j] = x[parents[j]] + G[parents[j]] @ (J[j] - J[parents[j]])
        joints.append(x)
        verts.append(np.einsum("nj,jab,njb->na", W, G, v[:, None, :] - J[None]) + W @ x)
    return np.array(joints), np.array(verts)


def node_or_skip():
    if shutil.which("node") is None or not (NPM / "node_modules" / "gltf-validator").exists() or not (
            NPM / "node_modules" / "three").exists():
        pytest.skip("node, three.js or gltf-validator missing (./dev.sh deps installs nodejs and the pinned npm "
                    "packages into SMPLCAP_NPM_DIR): the glb checks did not run")


def threejs_read(path, frames):
    r = subprocess.run(["node", str(HERE / "gltf_check.mjs"), str(NPM), str(path), str(FPS)] + [str(f) for f in frames],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    issues = got["issues"]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
    assert got["names"] == smplcap.smpl_joint_names()
    assert abs(got["duration"] - (T - 1) / FPS) < 1e-5
    return got


def test_glb_passes_the_validator_and_threejs_skins_it_like_smpl(capture):
    node_or_skip()
    frames = [0, 13, 24, 47]
    w = capture["world"]
    body = capture["body"]
    # With the pose correctives (the default): three.js's vertices are SMPL's forward.
    out = capture["dir"] / "motion.glb"
    s = smplcap.export(capture["result"], out)
    assert s["format"] == "glb" and s["num_frames"] == T and s["fps"] == FPS
    got = threejs_read(out, frames)
    smpl = body(betas=torch.tensor(w["betas"]).expand(T, -1), pose=torch.tensor(w["poses"]), transl=torch.tensor(w["transl"]))
    full = smpl.vertices.detach().numpy()
    err_j = max(np.abs(np.array(f["joints"]) - w["joints"][f["frame"]]).max() for f in got["frames"])
    err_v = max(np.abs(np.array(f["vertices"]).reshape(-1, 3) - full[f["frame"]]).max() for f in got["frames"])
    # Without them: linear blend skinning, against a NumPy skinning of the model's own arrays.
    lbs = capture["dir"] / "motion_lbs.glb"
    smplcap.export(capture["result"], lbs, pose_correctives=False)
    got2 = threejs_read(lbs, frames)
    joints, verts = lbs_reference(body, w["betas"], w["poses"], w["transl"])
    assert np.abs(joints - w["joints"]).max() < 1e-9  # the reference skeleton is SMPL's
    err_l = max(np.abs(np.array(f["vertices"]).reshape(-1, 3) - verts[f["frame"]]).max() for f in got2["frames"])
    corr = np.abs(verts - full).max()  # what the correctives move on this clip
    print(f"three.js: max joint error {err_j * 1e3:.4f} mm, skinned vertices vs SMPL forward {err_v * 1e3:.4f} mm "
          f"({out.stat().st_size / 1e6:.1f} MB); without correctives vs NumPy LBS {err_l * 1e3:.4f} mm "
          f"({lbs.stat().st_size / 1e6:.2f} MB; the correctives move vertices up to {corr * 1e3:.1f} mm)")
    assert err_j < 1e-3 and err_v < 1e-3 and err_l < 1e-3
    assert corr > 2e-3  # the clip bends joints enough for the correctives to matter


def test_tpose_bvh_rest_is_the_posed_smpl_tpose_and_moves_like_the_smpl_rest_bvh(capture):
    d = capture["dir"]
    smplcap.export(capture["result"], d / "smpl.bvh")
    s = smplcap.export(capture["result"], d / "tpose.bvh", rest_pose="tpose")
    assert s["format"] == "bvh"
    a, b = smplcap.bvh.read(d / "smpl.bvh"), smplcap.bvh.read(d / "tpose.bvh")
    w = capture["world"]
    names = smplcap.smpl_joint_names()
    order = [names.index(n) for n in a.names]  # BVH joints are in depth-first order
    assert a.names == b.names
    assert np.abs(a.positions / 100 - w["joints"][:, order]).max() < 1e-6  # m (6 decimals in cm and degrees)
    assert np.abs(b.positions - a.positions).max() < 1e-4  # cm: world joints unchanged by the rest pose
    # Rest: the offsets chained from the root equal SMPL posed in the T-pose (relative to its pelvis).
    body = capture["body"]
    rest = body(betas=torch.tensor(w["betas"]))
    rj = rest.joints[0].detach().numpy()
    tl = np.asarray(smplcap.mocap.smpl_tpose_rotations(torch.tensor(rj)))
    posed = body(betas=torch.tensor(w["betas"]), pose=torch.tensor(Rotation.from_matrix(tl).as_rotvec().reshape(1, 72)))
    pj = posed.joints[0].detach().numpy()
    pj = pj - pj[0]
    chained = np.zeros((len(b.names), 3))
    for k in range(len(b.names)):
        chained[k] = b.offsets[k] + (chained[b.parents[k]] if b.parents[k] >= 0 else 0)
    assert np.abs(chained / 100 - pj[order]).max() < 1e-6
    # The arms are level in that rest pose: shoulder, elbow, wrist and hand at one height, along ±x.
    for arm in ((16, 18, 20, 22), (17, 19, 21, 23)):
        assert np.ptp(pj[list(arm), 1]) < 1e-9 and np.ptp(pj[list(arm), 2]) < 1e-9
    assert pj[22, 0] > pj[16, 0] and pj[23, 0] < pj[17, 0]


def test_mixamo_names_units_and_resampling(capture):
    d = capture["dir"]
    smplcap.export(capture["result"], d / "mixamo_m.bvh", naming="mixamo", unit="m")
    m = smplcap.bvh.read(d / "mixamo_m.bvh")
    table = smplcap.mocap.bone_names("mixamo")
    assert table[0] == "mixamorig:Hips" and table[16] == "mixamorig:LeftArm" and len(set(table)) == 24
    smpl_names = smplcap.smpl_joint_names()
    assert m.names[0] == "mixamorig:Hips" and sorted(m.names) == sorted(table)
    w = capture["world"]
    order = [table.index(n) for n in m.names]
    assert np.abs(m.positions - w["joints"][:, order]).max() < 1e-5  # metres, 6 decimals
    # 30 → 60 fps: every second frame is an original one; the ones between are the slerp midpoints.
    s = smplcap.export(capture["result"], d / "m60.bvh", fps=60, unit="m")
    assert s["num_frames"] == 2 * T - 1
    m60 = smplcap.bvh.read(d / "m60.bvh")
    assert abs(m60.frame_time - 1 / 60) < 1e-9
    assert np.abs(m60.positions[::2] - w["joints"][:, [smpl_names.index(n) for n in m60.names]]).max() < 1e-5
    poses2, transl2 = smplcap.mocap.resample_motion(torch.tensor(w["poses"]), torch.tensor(w["transl"]), 30.0, 60.0)
    poses2, transl2 = np.asarray(poses2), np.asarray(transl2)
    for j in (0, 4, 16, 18):
        rots = Rotation.from_rotvec(w["poses"][:, 3 * j: 3 * j + 3])
        ref = Slerp(np.arange(T) / 30.0, rots)(np.arange(2 * T - 1) / 60.0)
        got = Rotation.from_rotvec(poses2[:, 3 * j: 3 * j + 3])
        assert (got.inv() * ref).magnitude().max() < 1e-9
    assert np.abs(transl2[1::2] - 0.5 * (w["transl"][:-1] + w["transl"][1:])).max() < 1e-12


def test_export_refuses_bad_arguments_and_leaves_nothing(capture, tmp_path):
    r = capture["result"]
    cases = [
        (dict(format="obj"), "format"),
        (dict(naming="unreal"), "naming"),
        (dict(rest_pose="apose"), "rest_pose"),
        (dict(unit="inch"), "unit"),
        (dict(format="glb", unit="cm"), "metres"),
        (dict(format="glb", rest_pose="tpose"), "tpose"),
        (dict(fps=-1), "fps"),
    ]
    for kw, word in cases:
        out = tmp_path / "x.bvh"
        with pytest.raises(smplcap.ConfigError, match=word):
            smplcap.export(r, out, **kw)
        assert not out.exists()
    with pytest.raises(smplcap.ConfigError, match="format"):
        smplcap.export(r, tmp_path / "x.txt")
    # A model whose joint count is not SMPL's (the synthetic model cut to 22 joints).
    import h5py
    m22 = tmp_path / "m22.h5"
    with h5py.File(capture["body"].source, "r") as src, h5py.File(m22, "w") as dst:
        for k in src:
            v = src[k][()]
            if k in ("J", "J_regressor"):
                v = v[:22]
            elif k == "kintree_table":
                v = v[:, :22]
            elif k == "weights":
                v = v[:, :22] / np.clip(v[:, :22].sum(1, keepdims=True), 1e-9, None)
            elif k == "posedirs":
                v = v[..., :21 * 9]
            dst[k] = v
    with pytest.raises(smplcap.ConfigError, match="22 joints; export needs SMPL's 24"):
        smplcap.export(r, tmp_path / "m.glb", body=str(m22))
    m22.unlink()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(smplcap.IoError, match="not a folder"):
        smplcap.export(r, blocker / "m.glb")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_fbx_says_when_blender_is_missing(capture, tmp_path):
    out = tmp_path / "m.fbx"
    with pytest.raises(smplcap.ConfigError, match="FBX export needs Blender"):
        smplcap.export(capture["result"], out, blender=str(tmp_path / "no-blender"))
    assert not out.exists()


def blender_or_skip():
    b = smplcap.mocap.find_blender()
    if not b:
        pytest.skip("Blender is not installed (./dev.sh deps installs Debian's blender): the Blender import "
                    "checks did not run")
    return b


def test_blender_imports_our_bvh_and_glb_with_the_same_joints(capture):
    blender = blender_or_skip()
    d = capture["dir"]
    jobs, expect = [], []
    smpl_names = smplcap.smpl_joint_names()
    w = capture["world"]
    for rest in ("smpl", "tpose"):
        for naming in ("smpl", "mixamo"):
            p = d / f"bl_{rest}_{naming}.bvh"
            smplcap.export(capture["result"], p, rest_pose=rest, naming=naming)
            jobs.append({"file": str(p), "frames": T, "fps": FPS})
            expect.append((0.01, smplcap.mocap.bone_names(naming)))
    glb = d / "bl.glb"
    smplcap.export(capture["result"], glb, naming="mixamo")
    mesh_frames = [0, 12, 24, 25, 47]
    jobs.append({"file": str(glb), "frames": T, "fps": FPS, "mesh_frames": mesh_frames})
    expect.append((1.0, smplcap.mocap.bone_names("mixamo")))
    fbx = d / "bl.fbx"
    smplcap.export(capture["result"], fbx)  # Blender's own FBX exporter on the glb
    assert fbx.stat().st_size > 10000 and fbx.read_bytes()[:18] == b"Kaydara FBX Binary"
    jobs.append({"file": str(fbx), "frames": T, "fps": FPS, "mesh_frames": mesh_frames})  # Blender's own FBX, imported back
    expect.append((1.0, smplcap.smpl_joint_names()))
    (d / "jobs.json").write_text(json.dumps(jobs))
    out = d / "blender.json"
    r = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                        str(HERE / "blender_joints.py"), "--", str(d / "jobs.json"), str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and out.exists(), r.stdout[-3000:] + r.stderr[-3000:]
    got = json.loads(out.read_text())
    worst = {}
    for job, res, (scale, table) in zip(jobs, got["results"], expect):
        pos = np.array(res["positions"])  # Blender world, z up: (x, y, z)_ours = (x, z, −y)
        ours_from_blender = np.stack([pos[..., 0], pos[..., 2], -pos[..., 1]], -1) * scale
        idx = [table.index(n) for n in res["names"]]
        assert sorted(idx) == list(range(24)), res["names"]
        err = np.abs(ours_from_blender - w["joints"][:, idx]).max()
        worst[pathlib.Path(job["file"]).name] = err * 1e3
        assert err < 1e-3, (job["file"], err)
    # The glb's mesh as Blender deforms it (shape keys + armature) is SMPL's forward, vertex for vertex
    # up to the importer's vertex order: every SMPL vertex has a Blender vertex within 1 mm and back.
    from scipy.spatial import cKDTree
    body = capture["body"]
    smpl = body(betas=torch.tensor(w["betas"]).expand(T, -1), pose=torch.tensor(w["poses"]), transl=torch.tensor(w["transl"]))
    full = smpl.vertices.detach().numpy()
    for res in got["results"][4:]:
        name = pathlib.Path(res["file"]).name
        assert len(res["meshes"]) == len(mesh_frames), name
        for k, mv in zip(mesh_frames, res["meshes"]):
            mv = np.array(mv)
            mv = np.stack([mv[:, 0], mv[:, 2], -mv[:, 1]], -1)
            assert len(mv) == full.shape[1], name
            there = cKDTree(mv).query(full[k])[0].max()
            back = cKDTree(full[k]).query(mv)[0].max()
            worst[f"{name} mesh"] = max(worst.get(f"{name} mesh", 0), max(there, back) * 1e3)
            assert there < 1e-3 and back < 1e-3, (name, k, there, back)
    print("Blender", got["version"], "max joint error (mm):", {k: round(v, 4) for k, v in worst.items()})


def test_cli_export(capture, tmp_path):
    from cli_util import cli, run
    out = tmp_path / "walk.bvh"
    r = run("export", capture["result"], "--out", out, "--rest-pose", "tpose", "--naming", "mixamo", "--fps", "15")
    assert "bvh, 24 frames at 15 fps" in r.stdout
    m = smplcap.bvh.read(out)
    assert m.names[0] == "mixamorig:Hips" and m.num_frames == 24 and abs(m.frame_time - 1 / 15) < 1e-9
    smplcap.export(capture["result"], tmp_path / "at30.bvh", naming="mixamo")
    a = smplcap.bvh.read(tmp_path / "at30.bvh")
    assert np.abs(m.positions - a.positions[::2]).max() < 1e-4  # 30 → 15 fps keeps every second frame (cm)
    bad = subprocess.run([cli(), "export", str(capture["result"]), "--out", str(tmp_path / "x.glb"), "--naming", "unreal"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "naming" in bad.stderr and "unreal" in bad.stderr
    assert not (tmp_path / "x.glb").exists()
