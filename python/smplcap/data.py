# SPDX-License-Identifier: BSD-3-Clause
"""Training data: dataset readers, preprocessing (SPEC.md §5) and the mixed loader.

Every dataset class takes the dataset as you have it on disk (its root folder or its annotation
file; a SPIN-style ``.npz`` works for any of them), is indexable and iterable, and is a
``torch.utils.data.Dataset``::

    import smplcap.data as D
    lsp = D.LSP("/data/lspet_dataset")          # joints.mat + images/
    len(lsp)                                    # 10000
    lsp.annotation(0)["keypoints2d"]            # [19, 3] original pixels, x, y, visibility
    sample = lsp[0]                             # dict: image [3,224,224], keypoints2d [19,3] in [-1,1], ...
    mixed = D.Mixed([lsp, D.COCO("/data/coco")], weights=[0.3, 0.7], mocap=[D.Mocap("cmu.npz")])
    batch = next(iter(mixed))                   # images [64,3,224,224], mocap_pose [192,72], ...

Keypoints are LSP-14 followed by 5 face points (``keypoint_names()``); a joint a dataset lacks is
0 with visibility 0. ``has_2d/has_3d/has_smpl/has_height`` say which labels a sample has.
"""
import os as _os

import torch as _torch
from torch.utils.data import Dataset as _Dataset, IterableDataset as _IterableDataset

from ._smplcap import data as _C

keypoint_names = _C.keypoint_names
flip_permutation = _C.flip_permutation
joint_map = _C.joint_map
joint_map_names = _C.joint_map_names
map_joints = _C.map_joints
unmap_joints = _C.unmap_joints
make_synthetic_data = _C.make_synthetic_data
flip_smpl_pose = _C.flip_smpl_pose
read_annotations = _C.read_annotations
read_mocap = _C.read_mocap
read_pose_set = _C.read_pose_set
write_pose_set = _C.write_pose_set
fit_poses_to_joints = _C.fit_poses_to_joints
read_ipi = _C.read_ipi
read_mpi_inf_3dhp_calibration = _C.read_mpi_inf_3dhp_calibration
Annotations = _C.Annotations
MocapSet = _C.MocapSet
MixedLoader = _C.MixedLoader
NUM_KEYPOINTS = _C.NUM_KEYPOINTS


class _ImageDataset(_Dataset):
    """Base of the image datasets: labels read once, samples cropped on access."""

    _format = "auto"

    def __init__(self, root, *, augment=False, crop_size=224, seed=0, check_images=False, skip_bad=False,
                 image_root="", imagenet_normalize=True, **reader_kwargs):
        path = _os.fspath(root)
        if path.endswith(".npz"):
            self.annotations = _C.read_spin_npz(path, check_images, skip_bad, image_root,
                                                reader_kwargs.pop("dataset", self._dataset_name()))
        else:
            self.annotations = self._read(path, check_images, skip_bad, image_root, **reader_kwargs)
        self.augment = augment
        self.crop_size = crop_size
        self.seed = seed
        self.epoch = 0
        self.imagenet_normalize = imagenet_normalize

    @classmethod
    def _dataset_name(cls):
        return cls.__name__.lower()

    def _read(self, path, check_images, skip_bad, image_root, **kw):
        return _C.read_annotations(path, self._format, check_images, skip_bad, image_root)

    def set_epoch(self, epoch):
        """Changes the augmentation draw (each sample's augmentation is a function of seed, index, epoch)."""
        self.epoch = int(epoch)

    def __len__(self):
        return len(self.annotations)

    @property
    def skipped(self):
        """Samples the reader dropped (with ``skip_bad=True``)."""
        return self.annotations.skipped

    def annotation(self, i):
        """The raw label of sample i as the file has it, in original image pixels (a dict)."""
        return self.annotations.annotation(i)

    def __getitem__(self, i):
        if not -len(self) <= i < len(self):
            raise IndexError(f"sample {i} out of range for {len(self)} samples")
        i = i % len(self)
        return _C.load_sample(self.annotations, i, crop_size=self.crop_size, augment=self.augment,
                              imagenet_normalize=self.imagenet_normalize, seed=self.seed, epoch=self.epoch)

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __repr__(self):
        return f"smplcap.data.{type(self).__name__}({self.annotations.source!r}, n={len(self)})"


class LSP(_ImageDataset):
    """LSP (3×14×N, 0 = visible) or LSP-extended (14×3×N, 1 = visible) ``joints.mat``."""
    _format = "lsp"


class MPII(_ImageDataset):
    """MPII: stacked-hourglass ``annot/*.h5`` or the official ``mpii_human_pose_v1_u12_1.mat``."""
    _format = "mpii"

    def _read(self, path, check_images, skip_bad, image_root, include_test=False, **kw):
        if path.endswith(".mat"):
            return _C.read_mpii_mat(path, check_images, skip_bad, image_root, include_test)
        return _C.read_mpii_h5(path, check_images, skip_bad, image_root)


class COCO(_ImageDataset):
    """COCO person keypoints JSON (17 → LSP-14 + 5 face points; neck and head top missing)."""
    _format = "coco"

    def _read(self, path, check_images, skip_bad, image_root, min_keypoints=0, **kw):
        return _C.read_coco(path, check_images, skip_bad, image_root, min_keypoints)


class H36M(_ImageDataset):
    """Human3.6M in the HMR/SPIN-style HDF5 layout (or SPIN's ``.npz``): 2D, 3D and SMPL labels."""
    _format = "h36m"


class MPIINF3DHP(_ImageDataset):
    """MPI-INF-3DHP training ``annot.mat`` (28 joints) or a SPIN ``.npz``; per-sample intrinsics from the
    ``camera.calibration`` beside annot.mat (``require_calibration=True`` makes a missing file an error)."""
    _format = "3dhp"

    @classmethod
    def _dataset_name(cls):
        return "mpi_inf_3dhp"

    def _read(self, path, check_images, skip_bad, image_root, frame_step=10, require_calibration=False, **kw):
        return _C.read_mpi_inf_3dhp(path, check_images, skip_bad, image_root, frame_step, require_calibration)


class IPI(_ImageDataset):
    """iPi-style mocap set: ``<root>/<sequence>/motion.bvh``, ``subject.json`` (``height_m``, cameras) and
    ``frames/<camera>/frame_%06d.jpg`` (docs/datasets.md). 3D joints from the BVH in each camera's frame (m),
    their projections as 2D labels, and the subject's height. ``frame_step`` keeps every n-th BVH frame;
    ``bvh_unit`` is metres per BVH unit (0.01 = centimetres)."""
    _format = "ipi"

    def _read(self, path, check_images, skip_bad, image_root, frame_step=1, bvh_unit=0.01, **kw):
        return _C.read_ipi(path, check_images, skip_bad, image_root, frame_step, bvh_unit)


class Mocap(_Dataset):
    """SMPL parameters for the discriminators (HDF5 / npz with ``poses``/``pose`` and ``betas``/``shape``)."""

    def __init__(self, path):
        self.set = _C.read_mocap(_os.fspath(path))

    def __len__(self):
        return len(self.set)

    def __getitem__(self, i):
        if not -len(self) <= i < len(self):
            raise IndexError(f"sample {i} out of range for {len(self)} samples")
        return {"pose": self.set.pose[i], "betas": self.set.betas[i]}

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]


class Mixed(_IterableDataset):
    """Batches mixed from several datasets with per-dataset weights, plus ``mocap_factor × batch_size``
    mocap samples, prepared by C++ worker threads; ``mixed[b]`` is batch b, identical for any
    number of workers for a given seed. Iterating yields batches forever (stop when you want)."""

    def __init__(self, datasets, weights=None, mocap=None, *, batch_size=64, mocap_factor=3, num_workers=2,
                 prefetch=4, seed=0, crop_size=224, augment=True, skip_bad=False):
        anns = [d.annotations if isinstance(d, _ImageDataset) else d for d in datasets]
        sets = [m.set if isinstance(m, Mocap) else m for m in (mocap or [])]
        self.loader = _C.MixedLoader(anns, list(weights or []), sets, batch_size=batch_size,
                                     mocap_factor=mocap_factor, num_workers=num_workers, prefetch=prefetch,
                                     seed=seed, crop_size=crop_size, augment=augment, skip_bad=skip_bad)

    def __getitem__(self, b):
        return self.loader.batch(b)

    def __iter__(self):
        self.loader.reset(0)
        while True:
            yield self.loader.next()

    @property
    def weights(self):
        return self.loader.weights
