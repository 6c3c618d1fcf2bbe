# SPDX-License-Identifier: BSD-3-Clause
"""Paths that are not UTF-8 from Python (docs/bad_input.md, GAP-12 and GAP-13's bytes paths): a file
name with the bytes \\xff\\xfe reaches the library as those bytes whether it is given as the str
os.listdir returns (with surrogates), as bytes or as a pathlib.Path, and names the library returns
come back as os.fsdecode gives them."""
import os
import pathlib

import pytest
import torch

import smplcap

RAW = b"m\xff\xfe"


def _names(tmp_path, ext):
    raw = os.fsencode(str(tmp_path)) + b"/" + RAW + ext.encode()
    text = os.fsdecode(raw)  # what os.listdir / os.fsdecode give for it: lone surrogates
    with pytest.raises(UnicodeEncodeError):
        text.encode("utf-8")
    return raw, text


def test_model_files_by_str_bytes_and_path(tmp_path, synthetic_model_path):
    raw, text = _names(tmp_path, ".h5")
    assert smplcap.make_synthetic_model(text) == text
    assert os.path.exists(raw) and os.fsencode(RAW + b".h5") in os.listdir(os.fsencode(str(tmp_path)))
    want = smplcap.SMPL(synthetic_model_path)(betas=torch.ones(1, 10) * 0.1).joints
    for name in (text, raw, pathlib.Path(text)):
        body = smplcap.SMPL(name)
        assert body.source == text  # the bytes, decoded as the file system does
        assert torch.allclose(body(betas=torch.ones(1, 10) * 0.1).joints, want)
        assert "\\xff\\xfe" in repr(body._native_object())
    assert set(smplcap.io.read_array_dict(text)) == set(smplcap.io.read_array_dict(raw))
    npz_raw, npz_text = _names(tmp_path, ".npz")
    smplcap.convert_model(pathlib.Path(text), npz_text)
    assert os.path.exists(npz_raw)


def test_capture_results_by_str_bytes_and_path(tmp_path, synthetic_model_path):
    body = smplcap.SMPL(synthetic_model_path, dtype="float64")
    T = 4
    r = smplcap.mocap.synthetic_result(body, torch.zeros(T, 72, dtype=torch.float64), torch.zeros(1, 10, dtype=torch.float64),
                                       torch.zeros(T, 3, dtype=torch.float64), width=64, height=64)
    raw, text = _names(tmp_path, ".h5")
    smplcap.io.write_capture_result(text, r)
    assert os.path.exists(raw)
    for name in (text, raw, pathlib.Path(text)):
        back = smplcap.io.read_capture_result(name)
        assert back.source == text and back.num_frames == T
        assert torch.allclose(back.theta, smplcap.io.read_capture_result(raw).theta)
    missing = os.fsencode(str(tmp_path)) + b"/none\xff.h5"
    with pytest.raises(smplcap.IoError, match=r"none\\xff\.h5"):  # the message keeps the bytes, as \xNN
        smplcap.io.read_capture_result(missing)


def test_openpose_folders_with_names_that_are_not_utf8(tmp_path):
    folder_raw = os.fsencode(str(tmp_path)) + b"/kp\xff"
    folder = os.fsdecode(folder_raw)
    people = torch.zeros(2, 1, 19, 3)
    people[:, 0, :, 0] = torch.arange(19.0) + 10
    people[:, 0, :, 1] = 20.0
    people[:, 0, :, 2] = 0.9
    files = smplcap.io.write_openpose(folder, people, stem="cl\xe9".encode("latin-1").decode("utf-8", "surrogateescape"))
    assert len(files) == 2 and all(os.path.exists(os.fsencode(f)) for f in files)
    seq = smplcap.io.read_openpose_sequence(folder)
    assert seq["files"] == files and seq["frame_index"] == [0, 1]
    assert smplcap.io.read_openpose(pathlib.Path(folder)).shape == (2, 1, 19, 3)


def test_a_binary_config_is_named_in_the_error(tmp_path):
    raw = os.fsencode(str(tmp_path)) + b"/c\xff.yaml"
    with open(raw, "wb") as f:
        f.write(b"\x00\x01\xff\xfe{[")
    with pytest.raises(smplcap.ConfigError, match=r"c\\xff\.yaml: (not valid YAML|expected a map)"):
        smplcap.resolve_config(os.fsdecode(raw))
