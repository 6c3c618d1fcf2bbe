# SPDX-License-Identifier: BSD-3-Clause
"""Training from Python: the same C++ trainer as ``smplcap train`` (smplcap::train).

    import smplcap
    summary = smplcap.train("configs/synthetic_small.yaml", overrides=["run.dir=runs/small"])
    summary = smplcap.train({"data": {"train": [{"path": "synth/h36m/h36m_train.h5"}]},
                             "model": {"depth": 18, "input_size": 128}})
    metrics = smplcap.evaluate("runs/small/checkpoints/best.pt", "configs/synthetic_small.yaml")
"""
import json as _json
import os as _os

from . import _smplcap

config_keys = _smplcap.train.config_keys


def _text(config):
    if isinstance(config, dict):
        return _json.dumps(config), "<dict>"  # JSON is YAML
    if isinstance(config, (str, _os.PathLike)):
        return None, _os.fspath(config)
    raise TypeError(f"config must be a path or a dict, got {type(config).__name__}")


def resolve_config(config, overrides=()):
    """The resolved config (every key) as YAML text; ConfigError naming the key on any problem."""
    text, source = _text(config)
    if text is None:
        with open(source, encoding="utf-8") as f:
            text = f.read()
    return _smplcap.train.resolve_config(text, list(overrides), source)


def train(config, overrides=(), resume=None):
    """Runs the trainer. ``config``: a YAML path or a dict of sections (run, model, data, optim,
    loss, dist); ``overrides``: ["key=value", ...] as ``--set``; ``resume``: a run folder to continue
    (then ``config`` may be None). Returns a dict: run_dir, steps, epoch, finished, images_per_s,
    last_train, last_val, baseline_val."""
    if resume is not None:
        return _smplcap.train.resume(_os.fspath(resume), list(overrides))
    text, source = _text(config)
    if text is None:
        return _smplcap.train.train_file(source, list(overrides))
    return _smplcap.train.train_text(text, list(overrides), source)


def evaluate(checkpoint, config, overrides=()):
    """MPJPE / PA-MPJPE (mm) and PCK@0.5 of a checkpoint on the config's data.val sets (or data.train)."""
    text, source = _text(config)
    if text is None:
        return _smplcap.train.evaluate_file(_os.fspath(checkpoint), source, list(overrides))
    return _smplcap.train.evaluate_text(_os.fspath(checkpoint), text, list(overrides))
