# SPDX-License-Identifier: BSD-3-Clause
"""Writes a torchvision ResNet fixture for the C++ equivalence test (tests/nets/nets_test.cpp).

Usage: /usr/bin/python3 torchvision_fixture.py OUT_DIR [DEPTH]
Writes OUT_DIR/resnet{D}.pth (torch.save of the state dict, an OrderedDict, as torchvision ships),
OUT_DIR/resnet{D}.npz (the same tensors, one array per key), OUT_DIR/images.npy [2,3,224,224] and
OUT_DIR/features.npy [2,F] (torchvision's pooled features in eval mode).
"""
import os
import sys

import numpy as np
import torch
import torchvision

out = sys.argv[1]
depth = int(sys.argv[2]) if len(sys.argv) > 2 else 50
os.makedirs(out, exist_ok=True)
torch.manual_seed(0)
model = getattr(torchvision.models, f"resnet{depth}")()
# Non-trivial batch-norm statistics, so folding is really tested.
with torch.no_grad():
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 1.5)
            m.weight.uniform_(0.5, 1.5)
            m.bias.uniform_(-0.1, 0.1)
model.eval()
sd = model.state_dict()
torch.save(sd, os.path.join(out, f"resnet{depth}.pth"))
np.savez(os.path.join(out, f"resnet{depth}.npz"), **{k: v.numpy() for k, v in sd.items()})
images = torch.randn(2, 3, 224, 224)
model.fc = torch.nn.Identity()
with torch.no_grad():
    feats = model(images)
np.save(os.path.join(out, "images.npy"), images.numpy())
np.save(os.path.join(out, "features.npy"), feats.numpy())
