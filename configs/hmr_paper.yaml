# SPDX-License-Identifier: BSD-3-Clause
# The paper's pretraining (Min et al. 2019, Section 2.1.3; SPEC.md §5): ResNet-50 from ImageNet
# weights, 64 images + 3 x 64 mocap samples per batch, Adam for 50 epochs then SGD for 10,
# lr 1e-4 (generator) / 1e-5 (discriminators), weight decay 1e-4, loss weights 60/60/100/1.
# Edit the dataset roots (docs/datasets.md says what each reader expects), then:
#   smplcap import-weights resnet50-0676ba61.pth --out /data/weights/resnet50_imagenet.npz
#   smplcap train --config configs/hmr_paper.yaml [--set run.device=cuda]
run:
  dir: runs/hmr_paper
  device: cpu            # cpu, cuda, cuda:1, ...
  threads: 0             # 0 = all cores
  seed: 0
  log_every: 20
  checkpoint_every: 2000
  validate_every: 0      # 0 = at each epoch end
model:
  depth: 50
  input_size: 224
  iterations: 3
  encoder_weights: /data/weights/resnet50_imagenet.npz   # torchvision ImageNet ResNet-50 (import-weights)
  mean_params: ""        # "" = documented default; or SPIN's smpl_mean_params.npz
  body_model: /data/smpl/SMPL_NEUTRAL.pkl
  disc_sigmoid: true
  dropout: 0.5
  freeze_bn: false
data:
  # Table 1. weight 0 everywhere = sample in proportion to dataset size.
  train:
    - {path: /data/lsp/joints.mat, format: lsp}                                      # LSP, 1,000 (2D)
    - {path: /data/lsp_ext/joints.mat, format: lsp}                                  # LSP-extended, 10,000 (2D)
    - {path: /data/mpii/annot/train.h5, format: mpii}                                # MPII, 20,000 (2D)
    - {path: /data/coco/annotations/person_keypoints_train2017.json, format: coco}  # COCO, 79,344 (14 + 5 face)
    - {path: /data/h36m/h36m_train.h5, format: h36m}                                 # Human3.6M, 312,188 (3D + SMPL)
    - {path: /data/mpi_inf_3dhp, format: 3dhp}                                       # MPI-INF-3DHP, 147,221 (3D)
    - {path: /data/ipi, format: ipi}                                                 # iPi-style set with heights, 20,955
  mocap:                 # SMPL parameters for the discriminators
    - {path: /data/mocap/h36m_mosh.npz}
    - {path: /data/mocap/cmu.npz}
    - {path: /data/mocap/posepriors.npz}
  val:
    - {path: /data/h36m/h36m_valid_protocol2.h5, format: h36m}
  batch_size: 64
  mocap_factor: 3
  num_workers: 4
  augment: true
  imagenet_normalize: true
  val_max_samples: 0
  skip_bad: false
optim:
  epochs_adam: 50
  epochs_sgd: 10
  steps_per_epoch: 0     # 0 = ceil(training samples / batch)
  lr_generator: 1.0e-4
  lr_discriminator: 1.0e-5
  weight_decay: 1.0e-4
  sgd_momentum: 0.9
  clip_grad_norm: 0      # 0 = off (the paper's setting)
loss:
  reproject: 60
  three_d: 60
  height: 1              # the paper's w_h is 100, with no unit; ours is on (Δh in cm)², where 100 swamped the rest (docs/training.md)
  adversarial: 1
dist:                    # torchrun-style; RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT win when set
  world_size: 1
  rank: 0
  master_addr: 127.0.0.1
  master_port: 29500
