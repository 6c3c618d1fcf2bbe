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
    if isinstance(config, (str, bytes, _os.PathLike)):
        return None, _os.fspath(config)
    raise TypeError(f"config must be a path or a dict, got {type(config).__name__}")


def _overrides(overrides):
    """``overrides`` as the list of "key=value" strings the C++ side takes (a dict works too)."""
    if isinstance(overrides, (str, bytes)):
        raise TypeError(f"overrides is a list of 'key=value' strings (as the CLI's --set), got the single string "
                        f"{overrides!r}: pass overrides=[{overrides!r}] (or a dict {{'key': value}})")
    if isinstance(overrides, dict):
        return [f"{k}={_json.dumps(v) if not isinstance(v, str) else v}" for k, v in overrides.items()]
    out = list(overrides)
    for o in out:
        if not isinstance(o, str):
            raise TypeError(f"overrides holds 'key=value' strings, got {type(o).__name__} {o!r}")
    return out


def resolve_config(config, overrides=()):
    """The resolved config (every key) as YAML text; ConfigError naming the key on any problem."""
    text, source = _text(config)
    if text is None:
        with open(source, "rb") as f:
            text = f.read()  # bytes: the C++ parser names the file in its error for text that is not YAML
    return _smplcap.train.resolve_config(text, _overrides(overrides), source)


def train(config=None, overrides=(), resume=None):
    """Runs the trainer. ``config``: a YAML path or a dict of sections (run, model, data, optim,
    loss, dist); ``overrides``: ["key=value", ...] as the CLI's ``--set`` (or a dict); ``resume``: a
    run folder to continue (then ``config`` is not needed: the folder's config.yaml is used).
    Returns a dict: run_dir, steps, epoch, finished, images_per_s, last_train, last_val,
    baseline_val."""
    if resume is not None:
        if config is not None:
            raise TypeError("smplcap.train: give a config for a new run or resume=RUN_DIR to continue one, not both "
                            "(a resumed run reads RUN_DIR/config.yaml; change keys with overrides=)")
        return _smplcap.train.resume(_os.fspath(resume), _overrides(overrides))
    if config is None:
        raise TypeError("smplcap.train: needs a config (a YAML path or a dict) or resume=RUN_DIR")
    text, source = _text(config)
    if text is None:
        return _smplcap.train.train_file(source, _overrides(overrides))
    return _smplcap.train.train_text(text, _overrides(overrides), source)


def evaluate(checkpoint, config, overrides=()):
    """MPJPE / PA-MPJPE (mm) and PCK@0.5 of a checkpoint on the config's data.val sets (or data.train)."""
    text, source = _text(config)
    if text is None:
        return _smplcap.train.evaluate_file(_os.fspath(checkpoint), source, _overrides(overrides))
    return _smplcap.train.evaluate_text(_os.fspath(checkpoint), text, _overrides(overrides))
