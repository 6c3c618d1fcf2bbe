#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Bodies/s of smplx's lbs() computation in plain PyTorch (a faithful copy of smplx/lbs.py, since
smplx itself cannot be installed here) against smplcap.SMPL through Python, on the same SMPL-size
synthetic model, float32, same thread count.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_body_baseline.py [--threads N] [--caching-allocator]

--caching-allocator installs smplcap's caching CPU allocator for the whole process, so it serves
smplx's tensors as much as smplcap's (a fair comparison of the two computations with buffer reuse).
"""
import argparse
import os
import tempfile
import time

import numpy as np
import torch
import torch.nn.functional as F

import smplcap


# ---- smplx/lbs.py (v0.1.28), verbatim in substance -------------------------------------------
def batch_rodrigues(rot_vecs, epsilon=1e-8):
    batch_size = rot_vecs.shape[0]
    device, dtype = rot_vecs.device, rot_vecs.dtype
    angle = torch.norm(rot_vecs + 1e-8, dim=1, keepdim=True)
    rot_dir = rot_vecs / angle
    cos = torch.unsqueeze(torch.cos(angle), dim=1)
    sin = torch.unsqueeze(torch.sin(angle), dim=1)
    rx, ry, rz = torch.split(rot_dir, 1, dim=1)
    zeros = torch.zeros((batch_size, 1), dtype=dtype, device=device)
    K = torch.cat([zeros, -rz, ry, rz, zeros, -rx, -ry, rx, zeros], dim=1).view((batch_size, 3, 3))
    ident = torch.eye(3, dtype=dtype, device=device).unsqueeze(dim=0)
    return ident + sin * K + (1 - cos) * torch.bmm(K, K)


def transform_mat(R, t):
    return torch.cat([F.pad(R, [0, 0, 0, 1]), F.pad(t, [0, 0, 0, 1], value=1)], dim=2)


def batch_rigid_transform(rot_mats, joints, parents):
    joints = torch.unsqueeze(joints, dim=-1)
    rel_joints = joints.clone()
    rel_joints[:, 1:] -= joints[:, parents[1:]]
    transforms_mat = transform_mat(rot_mats.reshape(-1, 3, 3), rel_joints.reshape(-1, 3, 1)).reshape(
        -1, joints.shape[1], 4, 4)
    transform_chain = [transforms_mat[:, 0]]
    for i in range(1, parents.shape[0]):
        transform_chain.append(torch.matmul(transform_chain[parents[i]], transforms_mat[:, i]))
    transforms = torch.stack(transform_chain, dim=1)
    posed_joints = transforms[:, :, :3, 3]
    joints_homogen = F.pad(joints, [0, 0, 0, 1])
    rel_transforms = transforms - F.pad(torch.matmul(transforms, joints_homogen), [3, 0, 0, 0, 0, 0, 0, 0])
    return posed_joints, rel_transforms


def lbs(betas, pose, v_template, shapedirs, posedirs, J_regressor, parents, lbs_weights):
    batch_size = max(betas.shape[0], pose.shape[0])
    device, dtype = betas.device, betas.dtype
    v_shaped = v_template + torch.einsum("bl,mkl->bmk", [betas, shapedirs])
    J = torch.einsum("bik,ji->bjk", [v_shaped, J_regressor])
    ident = torch.eye(3, dtype=dtype, device=device)
    rot_mats = batch_rodrigues(pose.view(-1, 3)).view([batch_size, -1, 3, 3])
    pose_feature = (rot_mats[:, 1:, :, :] - ident).view([batch_size, -1])
    pose_offsets = torch.matmul(pose_feature, posedirs).view(batch_size, -1, 3)
    v_posed = pose_offsets + v_shaped
    J_transformed, A = batch_rigid_transform(rot_mats, J, parents)
    W = lbs_weights.unsqueeze(dim=0).expand([batch_size, -1, -1])
    num_joints = J_regressor.shape[0]
    T = torch.matmul(W, A.view(batch_size, num_joints, 16)).view(batch_size, -1, 4, 4)
    homogen_coord = torch.ones([batch_size, v_posed.shape[1], 1], dtype=dtype, device=device)
    v_posed_homo = torch.cat([v_posed, homogen_coord], dim=2)
    v_homo = torch.matmul(T, torch.unsqueeze(v_posed_homo, dim=-1))
    verts = v_homo[:, :, :3, 0]
    return verts, J_transformed


def smplx_arrays(path):
    """The arrays of an smplcap .h5 model in the form lbs() takes: v_template, shapedirs, posedirs
    [207, 3N], J_regressor, parents (root -1), weights; float32."""
    import h5py
    with h5py.File(path, "r") as f:
        a = {k: torch.from_numpy(np.asarray(f[k])) for k in f.keys() if f[k].dtype.kind in "fiub"}
    parents = a["kintree_table"][0].long()
    parents[0] = -1
    return (a["v_template"].float(), a["shapedirs"].float(), a["posedirs"].float().reshape(-1, 207).T.contiguous(),
            a["J_regressor"].float(), parents, a["weights"].float())


def timeit(fn, min_time=1.0, min_iters=3):
    fn()  # warm-up
    n, start = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        el = time.perf_counter() - start
        if el >= min_time and n >= min_iters:
            return el / n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--batches", type=int, nargs="*", default=[1, 64, 1024])
    ap.add_argument("--caching-allocator", action="store_true",
                    help="use smplcap's caching CPU allocator for every tensor in the process")
    args = ap.parse_args()
    smplcap.set_caching_allocator(args.caching_allocator)
    torch.set_num_threads(args.threads)
    smplcap.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as d:
        path = smplcap.make_synthetic_model(os.path.join(d, "m.h5"))
        body = smplcap.SMPL(path)
        v_template, shapedirs, posedirs, J_regressor, parents, weights = smplx_arrays(path)
    print(f"threads={args.threads} model N={v_template.shape[0]} caching_allocator={args.caching_allocator}")
    # "native" calls the extension's SMPL directly, without the torch.nn.Module wrapper:
    # the difference is the wrapper's per-call cost.
    native = body._native_object()
    print(f"{'batch':>6} {'mode':<14} {'smplx bodies/s':>15} {'smplcap bodies/s':>17} {'speed-up':>9} "
          f"{'native bodies/s':>16}")
    for B in args.batches:
        torch.manual_seed(0)
        betas = torch.randn(B, 10)
        pose = torch.randn(B, 72) * 0.5
        for mode in ("forward", "fwd+bwd"):
            if mode == "forward":
                def ref():
                    with torch.no_grad():
                        lbs(betas, pose, v_template, shapedirs, posedirs, J_regressor, parents, weights)

                def ours():
                    with torch.no_grad():
                        body(betas=betas, pose=pose, return_keypoints=False)

                def ours_native():
                    with torch.no_grad():
                        native.forward(betas, None, None, None, pose, True, False)
            else:
                bg, pg = betas.clone().requires_grad_(), pose.clone().requires_grad_()

                def ref():
                    v, _ = lbs(bg, pg, v_template, shapedirs, posedirs, J_regressor, parents, weights)
                    v.sum().backward()

                def ours():
                    body(betas=bg, pose=pg, return_keypoints=False).vertices.sum().backward()

                def ours_native():
                    native.forward(bg, None, None, None, pg, True, False).vertices.sum().backward()
            t_ref, t_ours, t_native = timeit(ref), timeit(ours), timeit(ours_native)
            print(f"{B:>6} {mode:<14} {B / t_ref:>15.0f} {B / t_ours:>17.0f} {t_ref / t_ours:>8.1f}x {B / t_native:>16.0f}"
                  f"   ({t_ref * 1e3:.2f} ms vs {t_ours * 1e3:.2f} ms per batch)")
        with torch.no_grad():
            t_j = timeit(lambda: body.forward_joints(betas=betas, pose=pose))
        print(f"{B:>6} {'joints-only':<14} {'':>15} {B / t_j:>17.0f}")


if __name__ == "__main__":
    main()
