# SPDX-License-Identifier: BSD-3-Clause
"""torch.nn.Module faces of the native networks and body model.

`Hmr`, `Discriminator` and `SMPL` are ordinary `torch.nn.Module`s whose forward calls the C++ code:

- Hmr / Discriminator: the C++ module's parameters and buffers are registered on the Python side
  *as the very same tensors* (one TensorImpl, shared by both languages), under their C++ dotted
  names (`encoder.layer1.0.conv1.weight`, torchvision's). So autograd, torch.optim, `state_dict()`,
  `load_state_dict()` (in-place copies), DistributedDataParallel's gradient hooks and buffer
  broadcasts all act on what the C++ forward reads. `.to()`/`.cuda()`/`.double()` move the tensors
  in place (`param.data = ...`); where torch's `_apply` replaces a tensor object instead (buffers,
  or `torch.__future__.set_overwrite_module_params_on_conversion(True)`), `_apply` is overridden
  to point the C++ tensor at the new data and register it again, so both sides keep one tensor.
- SMPL: the model arrays are registered buffers (smplx's names and layouts). The C++ model
  precomputes derived arrays from them, so it is rebuilt from the buffers whenever one of them
  changed (new tensor, device, dtype or in-place write such as `load_state_dict`), checked on each
  call in O(number of buffers).
"""
from __future__ import annotations

import os
from typing import Any, Dict, Iterator, List, NamedTuple, Optional, Sequence, Tuple, Union

import torch
from torch import Tensor, nn

from . import _smplcap as _C

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["Hmr", "Discriminator", "SMPL", "Prediction", "CropResult", "CheckpointInfo",
           "save_checkpoint", "load_checkpoint"]


def _fspath(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


class _Node(nn.Module):
    """A container mirroring one C++ submodule (holds parameters/buffers under their names).

    It prints as the C++ module it mirrors (`Conv2d(3, 64, kernel_size=[7, 7], ...)`, `Bottleneck`),
    so `print(hmr)` shows the network's real structure, as torchvision's repr does."""

    def __init__(self, type_name: str = "Module", extra: str = ""):
        super().__init__()
        self._type_name = type_name
        self._extra = extra

    def _get_name(self) -> str:
        return self._type_name

    def extra_repr(self) -> str:
        return self._extra

    def forward(self, *args, **kwargs):  # pragma: no cover - never called
        raise RuntimeError("smplcap: this submodule mirrors a C++ one and has no forward of its own")


def _as_parameter(t: Tensor) -> Tensor:
    # The C++ tensor's Python object is kept alive with the TensorImpl (PyObject preservation), so
    # turning it into an nn.Parameter in place keeps identity on both sides.
    if not isinstance(t, nn.Parameter) or type(t) is not nn.Parameter:
        t.__class__ = nn.Parameter
    return t


class _NativeModule(nn.Module):
    """Base of the wrappers of C++ torch::nn modules (Hmr, Discriminator)."""

    def __init__(self, native: Any):
        super().__init__()
        self._native = native
        self._param_names: List[str] = []
        self._buffer_names: List[str] = []
        for name, type_name, extra in native._module_tree():
            owner, leaf = self._owner(name)
            owner.add_module(leaf, _Node(type_name, extra))
        for name, t in native._named_parameters_ordered():
            owner, leaf = self._owner(name)
            owner.register_parameter(leaf, _as_parameter(t))
            self._param_names.append(name)
        for name, t in native._named_buffers_ordered():
            owner, leaf = self._owner(name)
            owner.register_buffer(leaf, t)
            self._buffer_names.append(name)
        super().train(native.training)

    def _native_object(self) -> Any:
        """The C++ module (shares every tensor with this one)."""
        return self._native

    def _owner(self, dotted: str) -> Tuple[nn.Module, str]:
        *path, leaf = dotted.split(".")
        m: nn.Module = self
        for p in path:
            child = m._modules.get(p)
            if child is None:
                child = _Node()
                m.add_module(p, child)
            m = child
        return m, leaf

    def _resync(self) -> None:
        native = self._native
        for kind, items in (("p", native._named_parameters_ordered()), ("b", native._named_buffers_ordered())):
            for name, c in items:
                owner, leaf = self._owner(name)
                store = owner._parameters if kind == "p" else owner._buffers
                py = store[leaf]
                if py is c:
                    continue
                with torch.no_grad():
                    c.data = py.data  # the C++ tensor now holds the new data
                if kind == "p":
                    c.requires_grad_(py.requires_grad)
                    c.grad = py.grad
                store[leaf] = c

    def _apply(self, fn):
        super()._apply(fn)
        self._resync()
        return self

    def train(self, mode: bool = True):
        super().train(mode)
        self._native.train(mode)
        return self

    def __getstate__(self):
        raise TypeError(f"smplcap.{type(self).__name__} cannot be pickled; save its state_dict() instead")

    def __deepcopy__(self, memo):
        # torch::nn::Cloneable::clone: a new C++ module with copies of every tensor.
        other = type(self)._from_native(self._native._clone())
        other.train(self.training)
        return other


class Prediction:
    """Result of Hmr.predict, batched over the B images (attributes; `p["theta"]` also works).

    theta [B, 85]; cam [B, 3] (s, tx, ty in normalised crop coordinates); pose [B, 72] axis-angle;
    betas [B, 10]; with a body model: joints [B, 24, 3], keypoints3d [B, 19, 3], keypoints_crop
    [B, 19, 2] (crop coordinates in [-1, 1]), keypoints2d [B, 19, 2] (image pixels), vertices
    [B, N, 3] (when asked for); crops [B, 3, S, S] the network input; crop_center [B, 2] (pixels);
    crop_scale [B] (image -> crop); crop_to_image [B, 2, 3] float64, normalised crop coordinates ->
    image pixels (x = M[:, :2] n + M[:, 2]). Fields not computed are None.
    """

    __slots__ = ("theta", "cam", "pose", "betas", "joints", "keypoints3d", "keypoints_crop", "keypoints2d",
                 "vertices", "crops", "crop_center", "crop_scale", "crop_to_image")

    def __init__(self, **fields: Optional[Tensor]):
        for k in self.__slots__:
            setattr(self, k, fields.get(k))

    def __getitem__(self, key: str) -> Optional[Tensor]:
        if key not in self.__slots__:
            raise KeyError(key)
        return getattr(self, key)

    def keys(self) -> List[str]:
        return list(self.__slots__)

    def __repr__(self) -> str:
        parts = [f"{k}={tuple(getattr(self, k).shape)}" for k in self.__slots__ if getattr(self, k) is not None]
        return "Prediction(" + ", ".join(parts) + ")"


class CropResult(NamedTuple):
    """Hmr.crop_image's result: image [3, S, S] ImageNet-normalised, center [2] (pixels), scale."""
    image: Tensor
    center: Tensor
    scale: float


class CheckpointInfo:
    """What load_checkpoint read: format version, epoch and step (`info["epoch"]` also works)."""

    __slots__ = ("version", "epoch", "step")

    def __init__(self, version: int, epoch: int, step: int):
        self.version, self.epoch, self.step = version, epoch, step

    def __getitem__(self, key: str) -> int:
        if key not in self.__slots__:
            raise KeyError(key)
        return getattr(self, key)

    def __repr__(self) -> str:
        return f"CheckpointInfo(version={self.version}, epoch={self.epoch}, step={self.step})"


class Hmr(_NativeModule):
    """The HMR-style generator: ResNet encoder -> 3-iteration regressor (a torch.nn.Module).

    Hmr(depth=50, encoder_weights=None, mean_params=None, input_size=224, iterations=3)

    depth: ResNet depth of the encoder, 18, 34 or 50 (C++ HmrOptions::depth).
    encoder_weights: a torchvision state dict file (.pth as torch.save writes it, or .npz).
    mean_params: SPIN's smpl_mean_params.npz or HMR's .h5; None = s=0.9, global rotation pi about x.
    input_size: the square crop side S in pixels; predict() and crop_image() crop at this size.

    forward(x): x [B, 3, S, S] float RGB normalised with the ImageNet mean/std, of the network's
    dtype and device -> Theta [B, 85] in HMR's order [s, tx, ty | global_orient 3 | body_pose 69 |
    betas 10].
    """

    def __init__(self, depth: int = 50, encoder_weights: Optional[PathLike] = None,
                 mean_params: Optional[PathLike] = None, input_size: int = 224, iterations: int = 3,
                 fused_inference: bool = True, *, _native: Any = None):
        if _native is None:
            if isinstance(depth, bool) or not isinstance(depth, int) or depth not in (18, 34, 50):
                raise _C.ConfigError(f"Hmr(depth=...): the ResNet depth is 18, 34 or 50, got {depth!r}")
            _native = _C.Hmr(depth, _fspath(encoder_weights), _fspath(mean_params), input_size, iterations,
                             fused_inference)
        super().__init__(_native)

    @classmethod
    def _from_native(cls, native: Any) -> "Hmr":
        return cls(_native=native)

    @classmethod
    def load(cls, checkpoint: PathLike) -> "Hmr":
        """Creates an Hmr from a checkpoint file (see save_checkpoint); its options (depth,
        input_size, ...) are the checkpoint's."""
        return cls(_native=_C.Hmr.load(os.fspath(checkpoint)))

    def forward(self, x: Tensor) -> Tensor:
        """x [B, 3, S, S] (ImageNet-normalised float RGB) -> Theta [B, 85]."""
        return self._native.forward(x)

    def encode(self, x: Tensor) -> Tensor:
        """x [B, 3, H, W] (ImageNet-normalised float RGB) -> Z [B, F] (F = 2048 for depth 50, 512 for 18/34).

        In eval mode under torch.no_grad(), runs the batch-norm-folded channels-last encoder."""
        return self._native.encode(x)

    def decode(self, z: Tensor, init: Optional[Tensor] = None, all_iterations: bool = False):
        """Z [B, F] -> Theta [B, 85] (or the list of every iteration's Theta); init [B, 85] replaces
        the mean as the starting point."""
        return self._native.decode(z, init, all_iterations)

    @property
    def trained_on(self) -> dict:
        """What the checkpoint it was loaded from says it was trained on: known, checkpoint,
        body_model, body_model_hash (SMPL.hash), synthetic_renders_only (every training image set
        was make-synthetic-data's renders). capture warns on a real video with such a network."""
        return self._native.trained_on

    def predict(self, images, boxes=None, keypoints=None, smpl: Optional["SMPL"] = None,
                vertices: bool = False) -> Prediction:
        """Single-image inference (SPEC section 5), cropping at the network's input_size.

        images: a list of uint8 HxWx3 RGB arrays (smplcap.io.read_image) or float 3xHxW RGB tensors in [0, 1];
        boxes: [x0, y0, x1, y1] per image, or keypoints: [J, 2|3] per image (image pixels).
        With smpl (an smplcap.SMPL) also returns joints, keypoints3d, keypoints2d (pixels), vertices.
        """
        d = self._native.predict(images, boxes, keypoints, smpl, vertices)
        return Prediction(**d)

    def crop_image(self, image: Tensor, box) -> CropResult:
        """The network input for one image and box [4] = x0, y0, x1, y1 (image pixels):
        CropResult(image [3, S, S] with S = input_size, center [2] (pixels), scale (image -> crop))."""
        crop, center, scale = self._native.crop_image(image, torch.as_tensor(box))
        return CropResult(crop, center, scale)

    def load_encoder_weights(self, path: PathLike) -> None:
        """Loads a torchvision ResNet state dict (.pth / .npz) into the encoder."""
        self._native.load_encoder_weights(os.fspath(path))

    @property
    def depth(self) -> int:
        """The encoder's ResNet depth (18, 34 or 50)."""
        return self._native.depth

    @property
    def input_size(self) -> int:
        """S, the square crop side the network takes (pixels)."""
        return self._native.input_size

    @property
    def feature_dim(self) -> int:
        """F, the encoder's feature size (2048 for ResNet-50)."""
        return self._native.feature_dim

    @property
    def flops_per_image(self) -> int:
        return self._native.flops_per_image

    @property
    def mean_theta(self) -> Tensor:
        """[85] the regressor's starting point (a buffer)."""
        return self._native.mean_theta

    def extra_repr(self) -> str:
        return f"depth={self.depth}, input_size={self.input_size}, iterations={self._native.iterations}"


class Discriminator(_NativeModule):
    """The K+2 discriminators (SPEC section 4): 23 per-joint heads on a shared 9->32->32 trunk, the
    all-joints 736->1024->1024->1 head and the shape 10->10->5->1 head (a torch.nn.Module).

    forward(body_pose, betas): body_pose [B, 23, 3, 3] rotations or [B, 69] axis-angle, betas
    [B, 10] -> [B, 25] = [per-joint 23 | all-joints | shape].
    """

    def __init__(self, num_joints: int = 23, num_betas: int = 10, sigmoid: bool = True, *, _native: Any = None):
        super().__init__(_native if _native is not None else _C.Discriminator(num_joints, num_betas, sigmoid))

    @classmethod
    def _from_native(cls, native: Any) -> "Discriminator":
        return cls(_native=native)

    def forward(self, body_pose: Tensor, betas: Tensor) -> Tensor:
        return self._native.forward(body_pose, betas)

    def forward_theta(self, theta: Tensor) -> Tensor:
        """Theta [B, 85] -> [B, 25]."""
        return self._native.forward_theta(theta)

    @property
    def num_outputs(self) -> int:
        return self._native.num_outputs

    def extra_repr(self) -> str:
        return self._native._options_repr()


def save_checkpoint(path: PathLike, hmr: Hmr, discriminator: Optional[Discriminator] = None, *,
                    epoch: int = 0, step: int = 0) -> None:
    """Writes a checkpoint (generator, optional discriminator, options, format version) atomically
    (C++ smplcap::nets::save_checkpoint)."""
    _C._save_checkpoint(os.fspath(path), hmr, discriminator, epoch, step)


def load_checkpoint(path: PathLike, hmr: Hmr, discriminator: Optional[Discriminator] = None) -> CheckpointInfo:
    """Loads a checkpoint into existing networks (shapes checked, FormatError naming the key);
    returns its metadata (C++ smplcap::nets::load_checkpoint)."""
    d = _C._load_checkpoint(os.fspath(path), hmr, discriminator)
    return CheckpointInfo(d["version"], d["epoch"], d["step"])


_DTYPES = {"float32": torch.float32, "float": torch.float32, "torch.float32": torch.float32,
           "float64": torch.float64, "double": torch.float64, "torch.float64": torch.float64}


def _as_dtype(d) -> torch.dtype:
    if isinstance(d, torch.dtype):
        return d
    if str(d) not in _DTYPES:
        raise _C.ConfigError(f"dtype must be torch.float32 or torch.float64, got {d}")
    return _DTYPES[str(d)]


class SMPL(nn.Module):
    """The SMPL body model (smplx's lbs computation) as a torch.nn.Module.

        body = smplcap.SMPL("SMPL_NEUTRAL.pkl")          # .pkl, .npz or .h5; str or pathlib.Path
        out = body(betas=b, body_pose=p, global_orient=g, transl=t)
        out.vertices  # [B, N, 3]; out.joints [B, 24, 3]; out.keypoints [B, 19, 3]

    Buffers (smplx's names and layouts): v_template [N, 3], shapedirs [N, 3, S], posedirs [P, 3N],
    J_regressor [J, N], lbs_weights [N, J], faces [F, 3] int64, keypoint_regressor [19, N].
    `.to(device/dtype)` moves them; the native model is rebuilt from them when any changes. They
    are non-persistent buffers: the model file is their source, so they stay out of state_dict().
    Inputs may be torch tensors (autograd flows) or numpy arrays; omitted inputs are zeros.
    """

    _BUFFERS = ("v_template", "shapedirs", "posedirs", "J_regressor", "lbs_weights", "faces", "keypoint_regressor")

    def __init__(self, model_path: PathLike, num_betas: int = 10, dtype="float32", device="cpu"):
        super().__init__()
        native = _C.SMPL(model_path, num_betas, str(_as_dtype(dtype)), str(device))  # str, bytes or PathLike (_pathlike.py)
        self._adopt(native)

    def _adopt(self, native: Any) -> None:
        self._native = native
        self._source = native.source
        self._parents = list(native.parents)
        self._kp_from_file = native.has_keypoint_regressor_from_file
        # Not persistent: the model file is their source (SMPL.source), so an SMPL inside a user's
        # module does not add ~20 MB of constant arrays to every state_dict / checkpoint.
        for name in self._BUFFERS:
            self.register_buffer(name, getattr(native, name), persistent=False)
        self._key = self._buffer_key()

    def __deepcopy__(self, memo):
        other = SMPL.__new__(SMPL)
        nn.Module.__init__(other)
        other._native, other._source, other._parents = self._native, self._source, list(self._parents)
        other._kp_from_file = self._kp_from_file
        for name in self._BUFFERS:
            other.register_buffer(name, self._buffers[name].clone(), persistent=False)
        other._key = None  # built from its own buffers on first use
        other.train(self.training)
        return other

    def __getstate__(self):
        raise TypeError(f"smplcap.SMPL cannot be pickled (the model lives in C++); pickle its file path instead and "
                        f"build it again with smplcap.SMPL(path) where it is needed (this one: {self._source!r}), "
                        "or copy.deepcopy(body) within a process")

    def _buffer_key(self):
        return tuple((id(t), t._version, t.data_ptr(), t.dtype, t.device)
                     for t in (self._buffers[n] for n in self._BUFFERS))

    def _native_object(self) -> Any:
        """The native model built from the current buffers."""
        key = self._buffer_key()
        if key != self._key:
            b = self._buffers
            self._native = _C.SMPL._from_arrays(
                b["v_template"], b["shapedirs"], b["posedirs"], b["J_regressor"], b["lbs_weights"], b["faces"],
                self._parents, b["keypoint_regressor"] if self._kp_from_file else None, self._source)
            self._key = key
        return self._native

    def forward(self, betas=None, body_pose=None, global_orient=None, transl=None, pose=None,
                return_verts: bool = True, return_keypoints: bool = True):
        """betas [B, S' <= S], body_pose [B, 69]/[B, 23, 3]/[B, 23, 3, 3], global_orient [B, 3]/[B, 1, 3, 3],
        transl [B, 3]; or pose [B, 72]/[B, 24, 3]/[B, 24, 3, 3] instead of body_pose + global_orient.
        Returns SMPLOutput: vertices [B, N, 3], joints [B, 24, 3], keypoints [B, 19, 3], transforms
        [B, 24, 4, 4], rot_mats [B, 24, 3, 3]."""
        return self._native_object().forward(betas, body_pose, global_orient, transl, pose, return_verts,
                                             return_keypoints)

    def forward_joints(self, betas=None, body_pose=None, global_orient=None, transl=None, pose=None):
        """Joints-only path: joints, keypoints and transforms without skinning the whole mesh."""
        return self._native_object().forward_joints(betas, body_pose, global_orient, transl, pose)

    def height(self, betas) -> Tensor:
        """f_h(beta): rest-pose vertical extent of the shaped template, metres. [B, S'] -> [B]."""
        return self._native_object().height(betas)

    @property
    def parents(self) -> List[int]:
        """Kinematic tree parents (root -1)."""
        return list(self._parents)

    @property
    def num_vertices(self) -> int:
        return self._buffers["v_template"].shape[0]

    @property
    def num_joints(self) -> int:
        return self._buffers["lbs_weights"].shape[1]

    @property
    def num_betas(self) -> int:
        return self._buffers["shapedirs"].shape[2]

    @property
    def dtype(self) -> torch.dtype:
        return self._buffers["v_template"].dtype

    @property
    def device(self) -> str:
        return str(self._buffers["v_template"].device)

    @property
    def source(self) -> str:
        return self._source

    @property
    def hash(self) -> str:
        """SHA-256 of the model's arrays (C++ body::SMPL::hash(); the layout is in its docstring):
        capture results store it as ``model_hash`` and their consumers refuse another model's."""
        return self._native_object().hash

    @property
    def has_keypoint_regressor_from_file(self) -> bool:
        return self._kp_from_file

    def extra_repr(self) -> str:
        return (f"source='{self._source}', vertices={self.num_vertices}, joints={self.num_joints}, "
                f"betas={self.num_betas}")
