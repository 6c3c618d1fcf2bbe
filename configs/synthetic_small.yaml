# SPDX-License-Identifier: BSD-3-Clause
# A small model that trains in minutes on 2 CPU cores, on the synthetic sets of
# `smplcap make-synthetic-data` (training/synthetic_small.sh writes them and runs this):
#   smplcap make-synthetic-data --format h36m --count 600 --seed 1 --width 256 --height 256 --focal 480 --out data/synthetic/h36m_train
#   smplcap make-synthetic-data --format h36m --count 100 --seed 2 --width 256 --height 256 --focal 480 --out data/synthetic/h36m_val
#   smplcap make-synthetic-data --format lsp --count 200 --seed 3 --width 256 --height 256 --focal 480 --out data/synthetic/lsp
#   smplcap make-synthetic-data --format mocap --count 2000 --seed 4 --width 256 --height 256 --focal 480 --out data/synthetic/mocap
#   smplcap train --config configs/synthetic_small.yaml
run:
  dir: runs/synthetic_small
  device: cpu
  threads: 0
  seed: 0
  log_every: 10
  checkpoint_every: 100
  validate_every: 50
model:
  depth: 18
  input_size: 128
  iterations: 3
  body_model: synthetic
data:
  train:
    - {path: data/synthetic/h36m_train/h36m_train.h5, format: h36m, weight: 3}
    - {path: data/synthetic/lsp/joints.mat, format: lsp, weight: 1}
  mocap:
    - {path: data/synthetic/mocap/mocap.npz}
  val:
    - {path: data/synthetic/h36m_val/h36m_train.h5, format: h36m}
  batch_size: 32
  mocap_factor: 3
  num_workers: 1
optim:
  epochs_adam: 4
  epochs_sgd: 1
  steps_per_epoch: 60
  lr_generator: 1.0e-4
  lr_discriminator: 1.0e-5
  weight_decay: 1.0e-4
  clip_grad_norm: 100    # SGD at the Adam learning rates overshoots on this small set without it
