#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The height term's units in training (Eq. 7), measured: docs/training.md "The height term's units".

Eq. (7) L_height = ‖f_h(Θ) − height*‖² does not say in which unit the heights are. The same weight
w_h = 100 is a different loss in metres and in centimetres (× 10⁴). This trains the small synthetic
config (configs/synthetic_small.yaml: ResNet-18 at 128 px, 300 steps, fixed seed) three times on
the same data, order and seed, with an iPi-style set with heights added (the paper's Table 1 has
one), and only the height term changed:

  off  w_h = 0
  m2   w_h = 100 on (Δh in m)²
  cm2  w_h = 100 on (Δh in cm)²

then measures, on an iPi-style validation set of *other* subjects, |f_h(β̂) − height*| (cm) of
the predicted shape per image, and MPJPE / PA-MPJPE (mm) on that set and the H3.6M-style one.

    PYTHONPATH=build/python /usr/bin/python3 bench/height_units.py --bin build/bin/smplcap --work /tmp/hu

The library's Eq. (7) is on (Δh in cm)² (the decision this measurement made); the variants are
weights on that term (m2: 0.01 × (Δh in cm)² = 100 × (Δh in m)²). `--library-unit m` runs the same
variants on a build from before the decision, whose term was (Δh in m)².
"""
import argparse
import json
import os
import subprocess
import sys

import torch

import smplcap
import smplcap.data as D


def run(cmd):
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def make_data(bin_, root):
    common = ["--width", "256", "--height", "256", "--focal", "480"]
    sets = [("h36m", ["--count", "600", "--seed", "1"], "h36m_train"),
            ("h36m", ["--count", "100", "--seed", "2"], "h36m_val"),
            ("lsp", ["--count", "200", "--seed", "3"], "lsp"),
            ("mocap", ["--count", "2000", "--seed", "4"], "mocap"),
            # 60 subjects × 10 frames × 2 cameras with heights; validation: 20 other subjects.
            ("ipi", ["--count", "10", "--sequences", "60", "--seed", "11"], "ipi_train"),
            ("ipi", ["--count", "5", "--sequences", "20", "--seed", "12"], "ipi_val")]
    for fmt, args, name in sets:
        out = os.path.join(root, name)
        if not os.path.exists(out):
            run([bin_, "-q", "make-synthetic-data", "--format", fmt, *args, *common, "--out", out])


def config(root, name, weight, steps, val):
    d = lambda *p: os.path.join(root, *p)
    return f"""run:
  dir: {d('runs', name)}
  device: cpu
  threads: 0
  seed: 0
  log_every: 50
  checkpoint_every: 1000
  validate_every: 0
model:
  depth: 18
  input_size: 128
  iterations: 3
  body_model: synthetic
data:
  train:
    - {{path: {d('h36m_train', 'h36m_train.h5')}, format: h36m, weight: 3}}
    - {{path: {d('lsp', 'joints.mat')}, format: lsp, weight: 1}}
    - {{path: {d('ipi_train')}, format: ipi, weight: 1}}
  mocap:
    - {{path: {d('mocap', 'mocap.npz')}}}
  val:
    - {val}
  batch_size: 32
  mocap_factor: 3
  num_workers: 1
loss:
  height: {weight}
optim:
  epochs_adam: {steps * 4 // 5 // 60}
  epochs_sgd: {max(1, steps // 5 // 60)}
  steps_per_epoch: 60
  lr_generator: 1.0e-4
  lr_discriminator: 1.0e-5
  weight_decay: 1.0e-4
  clip_grad_norm: 100
"""


def height_error(checkpoint, body, root):
    hmr = smplcap.Hmr.load(checkpoint).eval()
    val = D.IPI(os.path.join(root, "ipi_val"), crop_size=hmr.input_size)
    err = []
    with torch.no_grad():
        for i0 in range(0, len(val), 32):
            batch = [val[i] for i in range(i0, min(len(val), i0 + 32))]
            x = torch.stack([b["image"] for b in batch])
            theta = hmr(x)
            h = body.height(theta[:, 75:85])
            gt = torch.tensor([float(b["height"]) for b in batch])
            err.append((h - gt).abs())
    e = torch.cat(err) * 100
    return float(e.mean()), float(e.median()), float(e.max())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin/smplcap")
    ap.add_argument("--work", default="/tmp/smplcap_height_units")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--variants", default="off,m2,cm2")
    ap.add_argument("--library-unit", choices=["cm", "m"], default="cm",
                    help="the unit of the build's Eq. (7) term (m: builds before the decision)")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    make_data(a.bin, a.work)
    model = os.path.join(a.work, "synthetic.h5")
    if not os.path.exists(model):
        smplcap.make_synthetic_model(model)
    body = smplcap.SMPL(model)
    spread = D.IPI(os.path.join(a.work, "ipi_val")).annotations.height
    print(f"validation heights: mean {float(spread.mean()):.3f} m, sd {float(spread.std()) * 100:.2f} cm; "
          f"|height* − mean| {float((spread - spread.mean()).abs().mean()) * 100:.2f} cm", flush=True)
    table = {}
    # Weights on (Δh in cm)²; a build with the m² term gets them × 10⁴.
    variants = {"off": 0.0, "m2": 0.01, "cm2": 100.0, "cm2_w10": 10.0, "cm2_w1": 1.0}
    scale = 1.0 if a.library_unit == "cm" else 1e4
    vals = {"ipi_val": f"{{path: {os.path.join(a.work, 'ipi_val')}, format: ipi}}",
            "h36m_val": f"{{path: {os.path.join(a.work, 'h36m_val', 'h36m_train.h5')}, format: h36m}}"}
    for name in a.variants.split(","):
        w = variants[name] * scale
        cfg = os.path.join(a.work, f"{name}.yaml")
        with open(cfg, "w") as f:
            f.write(config(a.work, name, w, a.steps, vals["ipi_val"]))
        ck = os.path.join(a.work, "runs", name, "checkpoints", "latest.pt")
        if not os.path.exists(ck):
            run([a.bin, "-q", "train", "--config", cfg])
        metrics = {}
        for vname, vline in vals.items():
            ecfg = os.path.join(a.work, f"{name}_{vname}.yaml")
            with open(ecfg, "w") as f:
                f.write(config(a.work, name, w, a.steps, vline))
            m = smplcap.evaluate(ck, ecfg)
            metrics.update({f"{vname}/{k.split('/')[-1]}": round(v, 2) for k, v in m.items()})
        mean, med, mx = height_error(ck, body, a.work)
        table[name] = {"height_err_cm_mean": mean, "height_err_cm_median": med, "height_err_cm_max": mx,
                       "metrics": metrics}
        print(name, json.dumps(table[name]), flush=True)
    with open(os.path.join(a.work, "height_units.json"), "w") as f:
        json.dump(table, f, indent=1)
    print("| variant | |Δh| mean cm | median | max | metrics |")
    for k, v in table.items():
        print(f"| {k} | {v['height_err_cm_mean']:.2f} | {v['height_err_cm_median']:.2f} | "
              f"{v['height_err_cm_max']:.2f} | {json.dumps(v['metrics'])} |")


if __name__ == "__main__":
    sys.exit(main())
