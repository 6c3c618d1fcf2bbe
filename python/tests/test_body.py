# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.SMPL against a Python implementation of the standard LBS computation (smplx's lbs(),
re-written here on plain torch), plus the smplx-style API."""
import numpy as np
import pytest
import torch

import smplcap
from conftest import sample_file


def reference_lbs(betas, pose, v_template, shapedirs, posedirs, J_regressor, parents, weights):
    """smplx.lbs.lbs re-implemented: pose [B,24,3] axis-angle, posedirs [N,3,P] (file layout)."""
    B = betas.shape[0]
    N = v_template.shape[0]
    v_shaped = v_template[None] + torch.einsum("bl,mkl->bmk", betas, shapedirs)
    J = torch.einsum("bik,ji->bjk", v_shaped, J_regressor)
    # batch_rodrigues as smplx writes it (angle of rot_vecs + 1e-8).
    rv = pose.reshape(-1, 3)
    angle = torch.norm(rv + 1e-8, dim=1, keepdim=True)
    rd = rv / angle
    c, s = torch.cos(angle)[:, None], torch.sin(angle)[:, None]
    rx, ry, rz = torch.split(rd, 1, dim=1)
    z = torch.zeros_like(rx)
    K = torch.cat([z, -rz, ry, rz, z, -rx, -ry, rx, z], dim=1).view(-1, 3, 3)
    R = (torch.eye(3, dtype=pose.dtype)[None] + s * K + (1 - c) * torch.bmm(K, K)).view(B, -1, 3, 3)
    pose_feature = (R[:, 1:] - torch.eye(3, dtype=pose.dtype)).view(B, -1)
    pd = posedirs.reshape(-1, posedirs.shape[-1]).T
    v_posed = v_shaped + torch.matmul(pose_feature, pd).view(B, N, 3)
    rel = J.clone()
    rel[:, 1:] -= J[:, parents[1:]]
    T = torch.cat([torch.cat([R, rel[..., None]], -1),
                   torch.tensor([0, 0, 0, 1], dtype=pose.dtype).expand(B, R.shape[1], 1, 4)], -2)
    chain = [T[:, 0]]
    for i in range(1, len(parents)):
        chain.append(chain[parents[i]] @ T[:, i])
    G = torch.stack(chain, 1)
    posed_joints = G[:, :, :3, 3]
    jh = torch.cat([J, torch.zeros_like(J[..., :1])], -1)[..., None]
    A = G - torch.nn.functional.pad(G @ jh, [3, 0])
    Tv = torch.matmul(weights, A.view(B, -1, 16)).view(B, N, 4, 4)
    vh = torch.cat([v_posed, torch.ones_like(v_posed[..., :1])], -1)
    verts = (Tv @ vh[..., None])[:, :, :3, 0]
    return verts, posed_joints


@pytest.fixture(scope="module")
def arrays(synthetic_model_path):
    import h5py
    with h5py.File(synthetic_model_path, "r") as f:
        return {k: torch.from_numpy(np.asarray(f[k])) for k in f.keys() if f[k].dtype.kind in "fiub"}


def test_agrees_with_reference_lbs_float32(synthetic_model_path, arrays):
    body = smplcap.SMPL(synthetic_model_path)
    g = torch.Generator().manual_seed(0)
    betas = torch.randn(8, 10, generator=g)
    pose = (torch.rand(8, 24, 3, generator=g) * 2 - 1) * 0.8
    transl = torch.randn(8, 3, generator=g)
    out = body(betas=betas, body_pose=pose[:, 1:].reshape(8, 69), global_orient=pose[:, 0], transl=transl)
    parents = arrays["kintree_table"][0].long().tolist()
    parents[0] = -1
    a = {k: v.double() for k, v in arrays.items() if v.dtype.is_floating_point}
    verts, joints = reference_lbs(betas.double(), pose.double(), a["v_template"], a["shapedirs"], a["posedirs"],
                                  a["J_regressor"], parents, a["weights"])
    verts = verts + transl.double()[:, None]
    joints = joints + transl.double()[:, None]
    assert out.vertices.dtype == torch.float32
    assert out.vertices.shape == (8, arrays["v_template"].shape[0], 3)
    # float32 rounding of a ~1 m-scale computation
    assert (out.vertices.double() - verts).abs().max() < 2e-5
    assert (out.joints.double() - joints).abs().max() < 2e-5
    kp = torch.einsum("kn,bnd->bkd", a["cocoplus_regressor"], verts)
    assert (out.keypoints.double() - kp).abs().max() < 2e-5


def test_float64_agrees_tightly(synthetic_model_path, arrays):
    body = smplcap.SMPL(synthetic_model_path, dtype=torch.float64)
    pose = torch.randn(3, 24, 3, dtype=torch.float64) * 0.5
    betas = torch.randn(3, 10, dtype=torch.float64)
    out = body(betas=betas, pose=pose)
    parents = body.parents
    a = {k: v.double() for k, v in arrays.items() if v.dtype.is_floating_point}
    verts, _ = reference_lbs(betas, pose, a["v_template"], a["shapedirs"], a["posedirs"], a["J_regressor"],
                             parents, a["weights"])
    # smplx's batch_rodrigues perturbs the angle by 1e-8 (norm(rot_vecs + 1e-8)): that, not float64
    # rounding, sets this bound.
    assert (out.vertices - verts).abs().max() < 5e-8


def test_api_names_defaults_and_numpy(synthetic_model_path):
    body = smplcap.SMPL(synthetic_model_path)
    out = body()  # every input omitted: batch 1, zeros
    assert out.vertices.shape[0] == 1
    assert torch.allclose(out.vertices[0], body.v_template)
    assert body.faces.dtype == torch.int64 and body.faces.shape[1] == 3
    assert body.parents[:4] == [-1, 0, 0, 0]
    # numpy inputs and [B,23,3] body_pose
    o2 = body(betas=np.zeros((2, 10), np.float32), body_pose=np.zeros((2, 23, 3), np.float32))
    assert o2.joints.shape == (2, 24, 3) and o2.keypoints.shape == (2, 19, 3)
    assert o2.transforms.shape == (2, 24, 4, 4)
    h = body.height(torch.zeros(1, 10))
    assert 1.6 < float(h) < 1.8
    j = body.forward_joints(betas=torch.zeros(2, 10))
    assert j.vertices is None and j.joints.shape == (2, 24, 3)


def test_autograd_through_inputs(synthetic_model_path):
    body = smplcap.SMPL(synthetic_model_path, dtype=torch.float64)
    betas = torch.zeros(1, 10, dtype=torch.float64, requires_grad=True)
    pose = torch.zeros(1, 69, dtype=torch.float64, requires_grad=True)
    transl = torch.zeros(1, 3, dtype=torch.float64, requires_grad=True)
    out = body(betas=betas, body_pose=pose, transl=transl)
    (out.vertices.sum() + out.keypoints.pow(2).sum()).backward()
    for t in (betas, pose, transl):
        assert t.grad is not None and torch.isfinite(t.grad).all()
    assert torch.allclose(transl.grad[0, 0], torch.tensor(body.num_vertices + 2 * out.keypoints[0, :, 0].sum().item(),
                                                          dtype=torch.float64))
    # Height gradient flows to betas
    b = torch.zeros(1, 10, requires_grad=True)
    smplcap.SMPL(synthetic_model_path).height(b).sum().backward()
    assert b.grad[0, 0] > 0


def test_formats_and_errors(synthetic_model_path, tmp_path):
    for ext in (".npz", ".pkl"):
        dst = str(tmp_path / ("m" + ext))
        smplcap.convert_model(synthetic_model_path, dst)
        a = smplcap.SMPL(synthetic_model_path)(body_pose=torch.ones(1, 69) * 0.1).vertices
        b = smplcap.SMPL(dst)(body_pose=torch.ones(1, 69) * 0.1).vertices
        assert torch.equal(a, b)
    with pytest.raises(OSError, match="missing.pkl"):
        smplcap.SMPL(str(tmp_path / "missing.pkl"))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="bad.npz"):
        smplcap.SMPL(str(bad))
    with pytest.raises(ValueError, match="betas"):
        smplcap.SMPL(synthetic_model_path)(betas=torch.zeros(1, 11))
    with pytest.raises(smplcap.Error):
        smplcap.SMPL(synthetic_model_path)(body_pose=torch.zeros(1, 5))


def test_pickle_refuses_code(tmp_path):
    import pickle
    import os

    class Evil:
        def __reduce__(self):
            return (os.system, ("echo pwned > " + str(tmp_path / "pwned"),))

    p = tmp_path / "evil.pkl"
    p.write_bytes(pickle.dumps({"v_template": Evil()}, protocol=2))
    with pytest.raises(ValueError, match="system"):
        smplcap.SMPL(str(p))
    assert not (tmp_path / "pwned").exists()


def test_geometry_helpers():
    w = torch.randn(10, 3, dtype=torch.float64)
    R = smplcap.geometry.batch_rodrigues(w)
    back = smplcap.geometry.rotation_matrix_to_axis_angle(R)
    assert torch.allclose(smplcap.geometry.batch_rodrigues(back), R, atol=1e-10)
    X = torch.randn(2, 7, 3)
    cam = torch.tensor([[2.0, 0.1, 0.2], [1.0, 0.0, 0.0]])
    p = smplcap.camera.weak_perspective_project(X, cam)
    assert torch.allclose(p, cam[:, :1, None] * X[..., :2] + cam[:, None, 1:])
    r = smplcap.geometry.procrustes_align(X.double(), 2 * X.double() + 1)
    assert torch.allclose(r["aligned"], 2 * X.double() + 1, atol=1e-10)


def test_caching_allocator_serves_repeated_batches(synthetic_model_path, arrays):
    """With smplcap's caching allocator on, repeated large forwards reuse blocks (hits counted) and
    give the same vertices as the Python reference; switching it off restores libtorch's own."""
    body = smplcap.SMPL(synthetic_model_path)
    torch.manual_seed(5)
    betas, pose = torch.randn(64, 10), torch.randn(64, 24, 3) * 0.5
    a = {k: v.float() for k, v in arrays.items() if v.dtype.is_floating_point}
    ref, _ = reference_lbs(betas, pose, a["v_template"], a["shapedirs"], a["posedirs"], a["J_regressor"],
                           body.parents, a["weights"])
    smplcap.set_caching_allocator(True)
    try:
        assert smplcap.caching_allocator_enabled()
        before = smplcap.caching_allocator_stats()
        for _ in range(3):
            with torch.no_grad():
                v = body(betas=betas, pose=pose).vertices  # [64, 6890, 3]: 5.3 MB, cached
            assert (v - ref).abs().max() < 2e-5
            del v
        after = smplcap.caching_allocator_stats()
        assert after["hits"] >= before["hits"] + 2
        big = torch.empty(4 << 20)  # PyTorch's own tensors come from it too (16 MiB)
        assert smplcap.caching_allocator_stats()["in_use_bytes"] >= after["in_use_bytes"] + (16 << 20)
        del big
    finally:
        smplcap.set_caching_allocator(False)
    assert not smplcap.caching_allocator_enabled()
    assert smplcap.caching_allocator_stats()["cached_bytes"] == 0


def test_the_first_model_decides_the_allocator_unless_the_user_opted_out(synthetic_model_path):
    """In a fresh interpreter: the first body model installs the caching allocator (the default),
    and smplcap.set_caching_allocator(False) called before it keeps libtorch's (core/allocator.h)."""
    import os
    import subprocess
    import sys
    code = ("import sys, smplcap\n"
            "opt_out = sys.argv[2] == 'out'\n"
            "assert smplcap.allocator_decision().startswith('pending'), smplcap.allocator_decision()\n"
            "if opt_out: smplcap.set_caching_allocator(False)\n"
            "body = smplcap.SMPL(sys.argv[1])\n"
            "print(smplcap.caching_allocator_enabled(), smplcap.allocator_decision())\n")
    env = {k: v for k, v in os.environ.items() if k != "SMPLCAP_CACHING_ALLOCATOR"}
    out = {}
    for mode in ("default", "out"):
        p = subprocess.run([sys.executable, "-c", code, str(synthetic_model_path), mode], env=env,
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        out[mode] = p.stdout.strip()
    assert out["default"].startswith("True caching: the default"), out
    assert out["out"] == "False libtorch's: set_caching_allocator(false)", out


def test_kinematic_chain_and_bvh_forward_kinematics():
    # geometry.chain_transforms against a numpy composition along the tree, and the BVH forward
    # kinematics (body/bvh_kinematics.h) of a real file against the same chain built by hand.
    g = smplcap.geometry
    rz = g.axis_rotation(torch.tensor([30.0, -60.0, 90.0], dtype=torch.float64), "Z").numpy()
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    np.testing.assert_allclose(rz[0], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
    L = g.rigid_transform(torch.tensor(rz), torch.tensor([[1.0, 0, 0], [0, 2.0, 0], [0, 0, 3.0]])).numpy()
    G = g.chain_transforms(torch.tensor(L), [-1, 0, 1]).numpy()
    np.testing.assert_allclose(G[2], L[0] @ L[1] @ L[2], atol=1e-12)
    with pytest.raises(smplcap.ConfigError, match="parents must come before"):
        g.chain_transforms(torch.tensor(L), [-1, 2, 1])
    d = smplcap.io.read_bvh(str(sample_file("bvh/bvh_test2.bvh")))
    local = smplcap.bvh_local_transforms(d)
    glob = smplcap.bvh_global_transforms(d)
    assert local.shape == glob.shape == (61, 23, 4, 4)
    want = np.empty_like(local)
    for j, p in enumerate(d["parents"]):
        want[:, j] = local[:, j] if p < 0 else want[:, p] @ local[:, j]
    np.testing.assert_allclose(glob, want, atol=1e-9)
    np.testing.assert_allclose(smplcap.bvh_global_positions(d), glob[:, :, :3, 3], atol=0)


def test_pickling_smpl_says_what_to_do(synthetic_model_path):
    import copy
    import pickle
    body = smplcap.SMPL(synthetic_model_path)
    with pytest.raises(TypeError, match=r"smplcap.SMPL cannot be pickled.*smplcap.SMPL\(path\)"):
        pickle.dumps(body)
    inside = torch.nn.Sequential(body)  # inside a user's module: the same message
    with pytest.raises(TypeError, match="smplcap.SMPL cannot be pickled"):
        pickle.dumps(inside)
    assert torch.equal(copy.deepcopy(body).v_template, body.v_template)
