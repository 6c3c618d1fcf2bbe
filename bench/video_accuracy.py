#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Closing-note checks of the video refinement (docs/video.md "Accuracy protocol").

Synthetic two-camera sequences with ground truth (`smplcap make-synthetic-data --format video`);
2D keypoints corrupted like a detector's (pixel noise, dropped joints, frames with left and right
swapped). Without trained weights the single-frame network is meaningless, so the latent codes are
built so that the initial decoding is a *noisy version of the ground truth*: per frame, z_t is fitted
(Adam) so that f_d(z_t) ≈ Θ*_t + ε_t with independent per-frame noise ε_t (jitter, like a
single-frame regressor's). The decoder is the ResNet-50-sized regressor (F = 2048) with random
weights (fc3 scaled up so that Θ can reach the targets). Then:
  * refinement vs single frame: MPJPE (LSP-14, mid-hip aligned, mm) and acceleration error (mm/frame²)
  * ablation: each term's weight set to 0 in turn
  * the height term: |f_h(T-pose frame) − height*| before/after

    PYTHONPATH=build/python /usr/bin/python3 bench/video_accuracy.py --bin build/bin/smplcap [--sequences 4]
"""
import argparse
import os
import subprocess
import tempfile

import numpy as np
import torch

import smplcap

SWAP = smplcap.data.flip_permutation()


def aa_from_R(R):
    return smplcap.geometry.rotation_matrix_to_axis_angle(R)


def mpjpe(pred, gt):  # [T, 19, 3] → mean mm, mid-hip aligned, LSP-14
    p = pred[:, :14] - pred[:, 2:4].mean(1, keepdim=True)
    g = gt[:, :14] - gt[:, 2:4].mean(1, keepdim=True)
    return float((p - g).norm(dim=-1).mean()) * 1000


def accel(pred, gt):
    p = pred[:, :14] - pred[:, 2:4].mean(1, keepdim=True)
    g = gt[:, :14] - gt[:, 2:4].mean(1, keepdim=True)
    ap = p[2:] - 2 * p[1:-1] + p[:-2]
    ag = g[2:] - 2 * g[1:-1] + g[:-2]
    return float((ap - ag).norm(dim=-1).mean()) * 1000


def fit_z(refiner, target, steps, seed):
    g = torch.Generator().manual_seed(seed)
    z = (torch.randn(target.shape[0], 2048, generator=g).relu()).requires_grad_(True)
    opt = torch.optim.Adam([z], lr=0.05)
    for _ in range(steps):
        opt.zero_grad()
        loss = (refiner.decode(z) - target).pow(2).sum()
        loss.backward()
        opt.step()
    return z.detach()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin/smplcap")
    ap.add_argument("--sequences", type=int, default=4)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--fit-steps", type=int, default=300)
    ap.add_argument("--pose-noise", type=float, default=0.08, help="rad, per pose component")
    ap.add_argument("--pixel-noise", type=float, default=3.0)
    ap.add_argument("--drop", type=float, default=0.1)
    ap.add_argument("--swap-frames", type=float, default=0.05)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--weight-height", type=float, default=25.0,
                    help="height term weight (25 = the paper's; the term is (100·Δh)², in cm², Eq. 16 of docs/video.md)")
    args = ap.parse_args()
    smplcap.set_num_threads(args.threads)
    torch.manual_seed(0)
    work = tempfile.mkdtemp(prefix="video_acc_")
    model = smplcap.make_synthetic_model(os.path.join(work, "m.h5"))
    body = smplcap.SMPL(model)
    hmr = smplcap.Hmr(depth=50)
    hmr.eval()
    with torch.no_grad():
        dict(hmr.named_parameters())["regressor.fc3.weight"].mul_(20.0)
    variants = {"refined": {}, "no 2d": {"weight_2d": 0.0}, "no 3d_init": {"weight_init": 0.0},
                "no smooth": {"weight_smooth": 0.0}, "no height": {"height": None, "tpose_frame": None},
                # The height term pulling f_h to a given height 5 cm off the body's own.
                "height +5cm": {"height_offset": 0.05}}
    rows = {k: [] for k in ["single"] + list(variants) if k != "height +5cm"}
    heights, heights5 = [], []
    for s in range(args.sequences):
        d = os.path.join(work, f"seq{s}")
        subprocess.run([args.bin, "-q", "make-synthetic-data", "--format", "video", "--model", "synthetic",
                        "--count", str(args.frames), "--seed", str(100 + s), "--out", d], check=True)
        gt = np.load(os.path.join(d, "ground_truth.npz"))
        pose = torch.from_numpy(gt["pose"]).float()
        betas = torch.from_numpy(gt["betas"]).float()
        height = float(gt["height"][0])
        T = pose.shape[0]
        rng = np.random.default_rng(s)
        for c in range(2):
            Rc = torch.from_numpy(gt["R"][c]).float()
            go = aa_from_R(Rc @ smplcap.geometry.batch_rodrigues(pose[:, :3]))
            pose_c = torch.cat([go, pose[:, 3:]], 1)
            out = body(betas=betas, pose=pose_c)
            kp3 = out.keypoints  # model frame, camera orientation
            # Detector-like 2D: noise, dropped joints, left/right swaps.
            det = torch.from_numpy(gt["keypoints2d"][c]).float().clone()
            det[..., :2] += torch.from_numpy(rng.normal(0, args.pixel_noise, det[..., :2].shape)).float()
            conf = torch.from_numpy(rng.uniform(0.5, 1.0, det.shape[:2])).float() * (det[..., 2] > 0)
            conf[torch.from_numpy(rng.uniform(size=conf.shape) < args.drop)] = 0
            for t in np.nonzero(rng.uniform(size=T) < args.swap_frames)[0]:
                det[t] = det[t, SWAP]
            det[..., 2] = conf
            boxes = smplcap.camera.keypoint_boxes(torch.from_numpy(gt["keypoints2d"][c]).float())
            A = smplcap.camera.crop_transforms(boxes)
            x = smplcap.camera.image_to_crop_points(det[..., :2].contiguous(), A).float()
            x = torch.where(conf.unsqueeze(-1) > 0, x, torch.zeros_like(x))
            # GT camera in the crop frame: least squares x = s·X + t on the clean 2D.
            xg = smplcap.camera.image_to_crop_points(torch.from_numpy(gt["keypoints2d"][c][..., :2]).float().contiguous(), A).float()
            X = kp3[..., :2]
            Xm, xm = X.mean(1, keepdim=True), xg.mean(1, keepdim=True)
            sc = ((X - Xm) * (xg - xm)).sum((1, 2)) / (X - Xm).pow(2).sum((1, 2))
            tc = (xm - sc.view(-1, 1, 1) * Xm).squeeze(1)
            theta_gt = torch.cat([sc[:, None], tc, pose_c, betas], 1)
            noise = torch.zeros_like(theta_gt)
            g = torch.Generator().manual_seed(1000 * s + c)
            noise[:, 3:6] = 0.5 * args.pose_noise * torch.randn(T, 3, generator=g)
            noise[:, 6:75] = args.pose_noise * torch.randn(T, 69, generator=g)
            noise[:, 75:] = 0.3 * torch.randn(T, 10, generator=g)
            noise[:, 0] = 0.03 * sc * torch.randn(T, generator=g)
            noise[:, 1:3] = 0.02 * torch.randn(T, 2, generator=g)
            base = smplcap.VideoRefiner(hmr, body, progress=False)
            z = fit_z(base, theta_gt + noise, args.fit_steps, s * 10 + c)
            for name, opts in variants.items():
                o = dict(iterations=args.iterations, lr=args.lr, height=height, tpose_frame=0, progress=False,
                         weight_height=args.weight_height)
                o.update(opts)
                given = height + o.pop("height_offset", 0.0)
                if o["height"] is not None:
                    o["height"] = given
                res = smplcap.refine_video(hmr, body, features=z, keypoints=x, confidences=conf, **o)
                if name == "refined":
                    rows["single"].append((mpjpe(res.keypoints_init, kp3), accel(res.keypoints_init, kp3)))
                    heights.append((abs(res.height_init - height), abs(res.height_refined - height)))
                    fit = float((res.theta_init - (theta_gt + noise)).abs().mean())
                    print(f"seq {s} cam {c}: z fit |Θ - Θ_noisy| mean {fit:.4f}; loss {float(res.losses['total'][0, 0]):.4g}"
                          f" -> {float(res.losses['total'][0, -1]):.4g}")
                if name == "height +5cm":
                    heights5.append((abs(res.height_init - given), abs(res.height_refined - given)))
                    continue
                rows[name].append((mpjpe(res.keypoints, kp3), accel(res.keypoints, kp3)))
    single = np.mean(rows["single"], 0)
    print(f"\n{'variant':<12} {'MPJPE mm':>9} {'accel':>8} {'MPJPE vs single':>16} {'accel vs single':>16} {'MPJPE vs full':>14}")
    full = np.mean(rows["refined"], 0)
    for k, v in rows.items():
        m = np.mean(v, 0)
        print(f"{k:<12} {m[0]:>9.2f} {m[1]:>8.2f} {100 * (m[0] / single[0] - 1):>+15.1f}% {100 * (m[1] / single[1] - 1):>+15.1f}%"
              f" {100 * (m[0] / full[0] - 1):>+13.1f}%")
    h = np.array(heights)
    print(f"\nheight error at the T-pose frame: before {100 * h[:, 0].mean():.2f} cm (max {100 * h[:, 0].max():.2f}),"
          f" after {100 * h[:, 1].mean():.2f} cm (max {100 * h[:, 1].max():.2f})")
    h = np.array(heights5)
    print(f"given height 5 cm above the true one: |f_h - given| before {100 * h[:, 0].mean():.2f} cm"
          f" (max {100 * h[:, 0].max():.2f}), after {100 * h[:, 1].mean():.2f} cm (max {100 * h[:, 1].max():.2f})")


if __name__ == "__main__":
    main()
