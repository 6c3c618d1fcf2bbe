#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Fits the training-pose set data/poses/cmu_poses.npz (data/motions.h) from CMU motion capture.

The source: the CMU Graphics Lab Motion Capture Database as BVH in the public repository
DragonForgedTheArtist/IClone-CMU-Mocap (commit below; data/poses/SOURCES.md has its terms). Run:

    /usr/bin/python3 tools/fit_cmu_poses.py --repo /path/to/IClone-CMU-Mocap(.git) \
        --out data/poses/cmu_poses.npz

`--repo` is a clone or a bare git directory of that repository; the BVH files are read from the
commit named by --commit (git show), so a clone at any other commit gives the same set.

Per clip: every `--step`-th frame (the files run at 60 fps; 6 = 10 fps, frame 0 skipped: it can
be the T-pose the repository's fix script prepends), BVH forward kinematics (smplcap.bvh_global_positions,
cm → m), the joints of JOINT_TABLE mapped to SMPL's, their bone directions kept with the synthetic
SMPL model's bone lengths (the skeletons' proportions differ: SMPL's joints could not reach the
mocap's; directions are what a pose is), then smplcap.data.fit_poses_to_joints (the SMPL forward,
Adam; one β per clip). Each frame gets a kind from its fitted joints (classify()). Prints the fit
residual per clip and per joint (mm): against the targets the poses were fitted to (the stored
`joints`) and against the mocap's own joint positions (bone lengths differ, so larger).

Deterministic: same repository commit, arguments and build → the same file.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np
import torch

SOURCE_REPO = "DragonForgedTheArtist/IClone-CMU-Mocap"
SOURCE_COMMIT = "79529f962ade3274163af53cd92179cee2ed9407"

# SMPL joint ← BVH joint (the repository's Character Creator rig, CC_Base_*), and the SMPL joint a
# bone starts from for the length transfer ("root" = the midpoint of the two hips in both).
# Left/right as the rig names them (SMPL's L_* is the body's left). Not mapped: SMPL's pelvis,
# spine1-3 and collars (the rigs place them differently; the hips, neck and shoulders fix the torso).
JOINT_TABLE = [
    # (smpl index, smpl name, bvh joint, parent smpl index or "root")
    (1, "L_Hip", "CC_Base_L_Thigh", "root"),
    (2, "R_Hip", "CC_Base_R_Thigh", "root"),
    (4, "L_Knee", "CC_Base_L_Calf", 1),
    (5, "R_Knee", "CC_Base_R_Calf", 2),
    (7, "L_Ankle", "CC_Base_L_Foot", 4),
    (8, "R_Ankle", "CC_Base_R_Foot", 5),
    (10, "L_Foot", "CC_Base_L_ToeBase", 7),
    (11, "R_Foot", "CC_Base_R_ToeBase", 8),
    (12, "Neck", "CC_Base_NeckTwist01", "root"),
    (15, "Head", "CC_Base_Head", 12),
    (16, "L_Shoulder", "CC_Base_L_Upperarm", 12),
    (17, "R_Shoulder", "CC_Base_R_Upperarm", 12),
    (18, "L_Elbow", "CC_Base_L_Forearm", 16),
    (19, "R_Elbow", "CC_Base_R_Forearm", 17),
    (20, "L_Wrist", "CC_Base_L_Hand", 18),
    (21, "R_Wrist", "CC_Base_R_Hand", 19),
    (22, "L_Hand", "CC_Base_L_Mid1", 20),
    (23, "R_Hand", "CC_Base_R_Mid1", 21),
]

# The clips (CMU subject_trial) and CMU's own description; chosen for the pose kinds of the
# paper's tasks: walking, jumps, raised arms, folded (crossed) arms, crouching down to the ground,
# plus general motion. (The snapshot lacks the files of 4 MiB and more: 01_02-07, 01_09-13, 03_03,
# 03_04 and 06_13 are not among them.)
CLIPS = [
    ("01_01", "playground - forward jumps, turn around"),
    ("01_08", "playground - climb, sit, dangle legs, rock back, lower self to ground"),
    ("01_14", "playground - climb, jump down, dangle, legs push off against"),
    ("02_01", "walk"),
    ("02_02", "walk"),
    ("02_03", "run/jog"),
    ("02_04", "jump, balance"),
    ("02_05", "punch/strike"),
    ("02_06", "bend over, scoop up, rise, lift arm"),
    ("02_07", "swordplay"),
    ("02_10", "wash self"),
    ("03_01", "walk on uneven terrain"),
    ("03_02", "walk on uneven terrain"),
    ("05_01", "walk"),
    ("05_02", "dance - expressive arms, pirouette"),
    ("05_03", "dance - sideways arabesque, turn step, folding arms"),
    ("05_04", "dance - sideways arabesque, folding arms, bending back"),
    ("05_05", "dance - quasi-cou-de-pied, raised leg above hip-height, jete en tourant"),
    ("05_12", "dance - arms held high, pointe tendue a terre, upper body rotation"),
    ("05_17", "dance - coupe dessous, grand jete en tourant"),
    ("05_18", "dance - attitude/arabesque, jete en tourant, bending back"),
    ("06_01", "walk"),
    ("06_02", "basketball - forward dribble"),
    ("06_14", "basketball - crossover dribble, shoot"),
    ("07_01", "walk"),
    ("07_02", "walk"),
    ("07_03", "walk"),
    ("07_04", "slow walk"),
    ("07_05", "slow walk"),
    ("07_06", "walk"),
    ("07_07", "walk"),
    ("07_08", "walk"),
    ("07_09", "walk"),
    ("07_10", "walk"),
    ("07_11", "walk"),
    ("07_12", "brisk walk"),
]

KINDS = ["walk", "jump", "arms_raised", "arms_crossed", "kneel", "squat", "other"]


def bvh_path(subject_trial):
    s, t = subject_trial.split("_")
    return "All_BVH/subjects/%03d/%03d_%s.bvh" % (int(s), int(s), t)


def retarget(targets, rest):
    """Targets [N, M, 3] (JOINT_TABLE order) with SMPL's bone lengths (rest [24, 3]), directions kept."""
    col = {j: k for k, (j, _, _, _) in enumerate(JOINT_TABLE)}
    root_t = 0.5 * (targets[:, col[1]] + targets[:, col[2]])
    root_r = 0.5 * (rest[1] + rest[2])
    out = np.empty_like(targets)
    for k, (j, _, _, parent) in enumerate(JOINT_TABLE):  # parents come first in the table
        p_t = root_t if parent == "root" else targets[:, col[parent]]
        p_o = root_t if parent == "root" else out[:, col[parent]]
        p_r = root_r if parent == "root" else rest[parent]
        d = targets[:, k] - p_t
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
        out[:, k] = p_o + d * np.linalg.norm(rest[j] - p_r)
    return out


def knee_angle(hip, knee, ankle):
    a, b = hip - knee, ankle - knee
    c = (a * b).sum(-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-9)
    return 180.0 - np.degrees(np.arccos(np.clip(c, -1, 1)))  # 0 = straight


def classify(joints, description):
    """Per-frame kind from the fitted SMPL joints [N, 24, 3] (y up), with the clip's floor."""
    y = joints[..., 1]
    floor = np.percentile(np.minimum(y[:, 10], y[:, 11]), 2)  # the toes' lowest (robust)
    stand_hip = np.percentile(0.5 * (y[:, 1] + y[:, 2]), 90) - floor
    hip_h = 0.5 * (y[:, 1] + y[:, 2]) - floor
    feet_up = np.minimum(np.minimum(y[:, 7], y[:, 8]), np.minimum(y[:, 10], y[:, 11])) - floor
    knees_low = np.minimum(y[:, 4], y[:, 5]) - floor
    kl = knee_angle(joints[:, 1], joints[:, 4], joints[:, 7])
    kr = knee_angle(joints[:, 2], joints[:, 5], joints[:, 8])
    # The body's left-right axis (hips), to tell crossed wrists.
    lr = joints[:, 1] - joints[:, 2]
    lr /= np.maximum(np.linalg.norm(lr, axis=1, keepdims=True), 1e-9)
    wl, wr = joints[:, 20], joints[:, 21]
    chest = 0.5 * (joints[:, 16] + joints[:, 17])
    crossed = (((wr - wl) * lr).sum(1) > 0.05) & (np.abs(wl[:, 1] - chest[:, 1]) < 0.35) & \
              (np.abs(wr[:, 1] - chest[:, 1]) < 0.35)
    raised = np.maximum(wl[:, 1], wr[:, 1]) > joints[:, 15, 1]
    kneel = knees_low < 0.12
    squat = ~kneel & (np.minimum(kl, kr) > 60) & (hip_h < 0.75 * stand_hip) & (feet_up < 0.10)
    # A jump: both feet off the floor for a short flight (≤ 1.2 s at the 10 fps kept), from the
    # floor and back; longer runs are climbing or hanging (the playground clips), not jumps.
    air = feet_up > 0.08
    jump = np.zeros_like(air)
    start = None
    for t in range(len(air) + 1):
        if t < len(air) and air[t]:
            start = t if start is None else start
        elif start is not None:
            if t - start <= 12 and start > 0 and t < len(air):
                jump[start:t] = True
            start = None
    walking = any(w in description for w in ("walk", "run"))
    kind = np.full(len(joints), KINDS.index("other"))
    kind[walking] = KINDS.index("walk")
    for name, mask in (("arms_raised", raised), ("arms_crossed", crossed), ("squat", squat), ("jump", jump),
                       ("kneel", kneel)):
        kind[mask] = KINDS.index(name)
    return kind


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repo", required=True, help="clone or bare git dir of " + SOURCE_REPO)
    ap.add_argument("--commit", default=SOURCE_COMMIT)
    ap.add_argument("--out", default="data/poses/cmu_poses.npz")
    ap.add_argument("--step", type=int, default=6, help="keep every step-th frame (60 fps files)")
    ap.add_argument("--iterations", type=int, default=600)
    ap.add_argument("--clips", default="", help="comma-separated subset of the clip ids (default: all)")
    a = ap.parse_args()
    torch.manual_seed(0)
    import smplcap
    smplcap.set_num_threads(0)
    with tempfile.TemporaryDirectory() as tmp:
        model = smplcap.SMPL(smplcap.make_synthetic_model(os.path.join(tmp, "synthetic.h5")))
        rest = model(pose=torch.zeros(1, 72)).joints[0].double().numpy()
        smpl_joints = [j for j, _, _, _ in JOINT_TABLE]
        wanted = set(a.clips.split(",")) if a.clips else None
        poses, betas, clip, frame, kind, joints, resid, raw_resid, per_joint = [], [], [], [], [], [], [], [], []
        ids = []
        for c, (st, desc) in enumerate([x for x in CLIPS if not wanted or x[0] in wanted]):
            text = subprocess.run(["git", "--git-dir", a.repo if a.repo.endswith(".git") or os.path.isfile(
                os.path.join(a.repo, "HEAD")) else os.path.join(a.repo, ".git"), "show", "%s:%s" % (a.commit, bvh_path(st))],
                capture_output=True, check=True).stdout
            path = os.path.join(tmp, st + ".bvh")
            with open(path, "wb") as f:
                f.write(text)
            b = smplcap.io.read_bvh(path)
            names = {n: k for k, n in enumerate(b["names"])}
            missing = [n for _, _, n, _ in JOINT_TABLE if n not in names]
            if missing:
                sys.exit("%s: no joint %s" % (bvh_path(st), ", ".join(missing)))
            pos = np.asarray(smplcap.bvh_global_positions(b)) * 0.01  # cm → m
            keep = np.arange(1, len(pos), a.step)
            raw = pos[keep][:, [names[n] for _, _, n, _ in JOINT_TABLE]]
            tg = retarget(raw, rest)
            fit = smplcap.data.fit_poses_to_joints(model, torch.from_numpy(tg).float(), smpl_joints,
                                                   iterations=a.iterations)
            out = model.forward_joints(pose=fit["poses"], betas=fit["betas"].expand(len(keep), 10), transl=fit["transl"])
            all_j = out.joints.double().numpy()
            k = classify(all_j, desc)
            # Against the mocap's own positions: the fitted joints moved to the raw hips' midpoint.
            shift = 0.5 * (raw[:, 0] + raw[:, 1]) - 0.5 * (tg[:, 0] + tg[:, 1])
            raw_r = np.linalg.norm(fit["joints"].double().numpy() + shift[:, None] - raw, axis=2).mean(1) * 1000
            ids.append("cmu_" + st)
            poses.append(fit["poses"])
            betas.append(fit["betas"].expand(len(keep), 10))
            clip.append(torch.full((len(keep),), c, dtype=torch.long))
            frame.append(torch.from_numpy(keep))
            kind.append(torch.from_numpy(k))
            joints.append(torch.from_numpy(tg).float() - fit["transl"].unsqueeze(1))
            resid.append(fit["residual_mm"])
            raw_resid.append(raw_r)
            per_joint.append((fit["joints"] - torch.from_numpy(tg).float()).norm(dim=2) * 1000)
            counts = np.bincount(k, minlength=len(KINDS))
            print("%s %-60s %4d frames, residual %.1f mm (max %.1f), vs the mocap's joints %.1f mm; %s" % (
                st, desc[:60], len(keep), fit["residual_mm"].mean(), fit["residual_mm"].max(), raw_r.mean(),
                " ".join("%s=%d" % (KINDS[i], n) for i, n in enumerate(counts) if n)), flush=True)
        s = {"poses": torch.cat(poses), "betas": torch.cat(betas), "clip": torch.cat(clip), "frame": torch.cat(frame),
             "clips": ids, "kind": torch.cat(kind), "kinds": KINDS,
             "joint_index": torch.tensor(smpl_joints), "joints": torch.cat(joints), "residual_mm": torch.cat(resid)}
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        smplcap.data.write_pose_set(s, a.out)
        r = s["residual_mm"]
        pj = torch.cat(per_joint).mean(0)
        print("wrote %s: %d frames of %d clips, %d bytes" % (a.out, len(r), len(ids), os.path.getsize(a.out)))
        print("residual (mm per joint, vs the fitted targets): mean %.1f, median %.1f, 95th %.1f, max %.1f" % (
            r.mean(), r.median(), r.quantile(0.95), r.max()))
        print("residual vs the mocap's own joint positions (other bone lengths): mean %.1f mm" % np.concatenate(raw_resid).mean())
        print("per joint (mm): " + ", ".join("%s %.1f" % (n, e) for (_, n, _, _), e in zip(JOINT_TABLE, pj)))
        counts = np.bincount(s["kind"].numpy(), minlength=len(KINDS))
        print("frames per kind: " + ", ".join("%s %d" % (KINDS[i], n) for i, n in enumerate(counts)))


if __name__ == "__main__":
    main()
