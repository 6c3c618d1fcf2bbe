# SPDX-License-Identifier: BSD-3-Clause
"""Every path argument of the native API accepts `str`, `bytes` and `os.PathLike` (pathlib.Path).

The extension's functions take `std::string` paths (which accept `str` and `bytes`). Instead of a
second signature per function, each native function, static method and constructor is wrapped
once at import so that any argument that is an `os.PathLike` is passed as `os.fspath(arg)`, and a
`str` that cannot be UTF-8 encoded (the surrogates `os.listdir` gives for a file name that is not
UTF-8) is passed as `os.fsencode(arg)`, the name's own bytes; other arguments pass unchanged (an
`os.PathLike` or such a str is never a valid non-path argument, so the rule is exact). Paths the
library returns come back as `os.fsdecode` would give them. The same wrapper passes the
torch.nn.Module faces (smplcap.SMPL, Hmr, Discriminator) as the native objects they hold.
"""
from __future__ import annotations

import functools
import os
import types
from typing import Any, Callable

_BUILTIN = (types.BuiltinFunctionType, types.BuiltinMethodType)


def _undecodable(a) -> bool:
    """A str holding surrogates (a non-UTF-8 file name as os.listdir / os.fsdecode give it)."""
    if not isinstance(a, str) or a.isascii():
        return False
    try:
        a.encode("utf-8")
        return False
    except UnicodeEncodeError:
        return True


def _special(a) -> bool:
    # Paths, and the torch.nn.Module faces of smplcap.SMPL / Hmr / Discriminator (python/smplcap/_modules.py),
    # which every native function receives as the native object they wrap.
    return isinstance(a, os.PathLike) or _undecodable(a) or (not isinstance(a, type) and hasattr(type(a), "_native_object"))


def _needs(args, kwargs) -> bool:
    for a in args:
        if _special(a):
            return True
    for a in kwargs.values():
        if _special(a):
            return True
    return False


def _one(a):
    if isinstance(a, os.PathLike):
        a = os.fspath(a)
        return os.fsencode(a) if _undecodable(a) else a
    if _undecodable(a):
        return os.fsencode(a)
    if not isinstance(a, type) and hasattr(type(a), "_native_object"):
        return a._native_object()
    return a


def _convert(args, kwargs):
    args = tuple(_one(a) for a in args)
    kwargs = {k: _one(v) for k, v in kwargs.items()}
    return args, kwargs


def _wrap(fn: Callable) -> Callable:
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any):
        if _needs(args, kwargs):
            args, kwargs = _convert(args, kwargs)
        return fn(*args, **kwargs)

    wrapper.__smplcap_pathlike__ = True  # type: ignore[attr-defined]
    return wrapper


def _wrap_class(cls: type) -> None:
    for name, attr in list(vars(cls).items()):
        if name == "__init__" or not name.startswith("_") or name == "_from_arrays":
            if isinstance(attr, staticmethod):
                inner = attr.__func__
                if not getattr(inner, "__smplcap_pathlike__", False):
                    setattr(cls, name, staticmethod(_wrap(inner)))
            elif callable(attr) and type(attr).__name__ in ("instancemethod", "function", "builtin_function_or_method") \
                    and not getattr(attr, "__smplcap_pathlike__", False):
                setattr(cls, name, _wrap(attr))


def accept_pathlike(module: types.ModuleType, _seen=None) -> None:
    """Wraps the functions and classes of a native (sub)module in place."""
    seen = _seen if _seen is not None else set()
    if id(module) in seen:
        return
    seen.add(id(module))
    for name, attr in list(vars(module).items()):
        if name.startswith("__"):
            continue
        if isinstance(attr, _BUILTIN) and not getattr(attr, "__smplcap_pathlike__", False):
            setattr(module, name, _wrap(attr))
        elif isinstance(attr, type) and "_smplcap" in (attr.__module__ or "") and not issubclass(attr, BaseException):
            _wrap_class(attr)
        elif isinstance(attr, types.ModuleType) and "_smplcap" in attr.__name__:
            accept_pathlike(attr, seen)
