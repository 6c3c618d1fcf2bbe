# SPDX-License-Identifier: BSD-3-Clause
"""The trainer from Python (smplcap.train, the C++ trainer) and from the CLI: dict configs, config
errors (exit status 1, nothing written), evaluate, and 2 local ranks (Gloo on loopback) giving the
same first steps as 1 rank with the same global batch."""
import json
import os
import pathlib
import subprocess

import pytest
import torch

import smplcap
from cli_util import cli  # noqa: E402




@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    d = tmp_path_factory.mktemp("synthetic_sets")
    for fmt, sub, n, seed in (("h36m", "h36m", 8, 1), ("h36m", "val", 4, 2), ("mocap", "mocap", 32, 4)):
        subprocess.run([cli(), "-q", "make-synthetic-data", "--format", fmt, "--count", str(n), "--seed", str(seed),
                        "--width", "96", "--height", "96", "--focal", "180", "--out", str(d / sub)],
                       check=True, capture_output=True, timeout=300)
    return d


def tiny(sets, run_dir, **optim):
    cfg = {
        "run": {"dir": str(run_dir), "threads": 1, "seed": 3, "log_every": 1, "checkpoint_every": 0},
        "model": {"depth": 18, "input_size": 32},
        "data": {"train": [{"path": str(sets / "h36m" / "h36m_train.h5"), "format": "h36m"}],
                 "mocap": [{"path": str(sets / "mocap" / "mocap.npz")}],
                 "batch_size": 4, "mocap_factor": 2, "num_workers": 0},
        "optim": {"epochs_adam": 1, "epochs_sgd": 0, "steps_per_epoch": 2, "clip_grad_norm": 100},
    }
    cfg["optim"].update(optim)
    return cfg


def read_log(run_dir):
    with open(pathlib.Path(run_dir) / "log.jsonl") as f:
        return [json.loads(line) for line in f]


def test_train_from_dict_and_evaluate(sets, tmp_path):
    cfg = tiny(sets, tmp_path / "run")
    cfg["data"]["val"] = [{"path": str(sets / "val" / "h36m_train.h5"), "format": "h36m"}]
    s = smplcap.train(cfg)
    assert s["steps"] == 2 and s["finished"]
    assert s["last_val"]["val/mpjpe"] > 0 and s["baseline_val"]["val/mpjpe"] > 0
    steps = [r for r in read_log(tmp_path / "run") if "loss/total" in r]
    assert [r["step"] for r in steps] == [1, 2]
    assert all(r["loss/discriminator"] > 0 for r in steps)
    m = smplcap.evaluate(tmp_path / "run" / "checkpoints" / "latest.pt", cfg)
    assert abs(m["val/mpjpe"] - s["last_val"]["val/mpjpe"]) < 1e-3
    # The resolved config reads back through YAML with the same values.
    text = (tmp_path / "run" / "config.yaml").read_text()
    assert "depth: 18" in text
    assert smplcap.resolve_config(str(tmp_path / "run" / "config.yaml")) == text


def test_config_errors(sets, tmp_path):
    cfg = tiny(sets, tmp_path / "run")
    cfg["optim"]["lr_generater"] = 1e-3
    with pytest.raises(smplcap.ConfigError, match="did you mean 'optim.lr_generator'"):
        smplcap.train(cfg)
    assert not (tmp_path / "run").exists()
    cfg = tiny(sets, tmp_path / "run")
    cfg["data"]["train"][0]["path"] = str(tmp_path / "missing.h5")
    with pytest.raises(smplcap.ConfigError, match=r"data\.train\[0\]\.path"):
        smplcap.train(cfg)
    with pytest.raises(TypeError):
        smplcap.train(42)
    # From the CLI: exit status 1, the key named, nothing written.
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"run: {{dir: {tmp_path / 'cli_run'}}}\nmodel: {{depth: fifty}}\n")
    r = subprocess.run([cli(), "train", "--config", str(bad)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    assert "model.depth" in r.stderr
    assert not (tmp_path / "cli_run").exists()


def test_two_ranks_match_one_rank(sets, tmp_path):
    # Same global batch (4) on 1 rank and on 2 ranks of 2: batch norms on running statistics and no
    # dropout (both are per-rank otherwise), SGD; the data all have the same labels, so every
    # masked mean has the same count on each rank.
    logs = {}
    for nproc in (1, 2):
        cfg = tiny(sets, tmp_path / f"run{nproc}", epochs_adam=0, epochs_sgd=1, steps_per_epoch=3,
                   lr_generator=1e-3, lr_discriminator=1e-3, clip_grad_norm=100)
        cfg["model"].update({"freeze_bn": True, "dropout": 0.0})
        path = tmp_path / f"cfg{nproc}.json"
        path.write_text(json.dumps(cfg))
        env = dict(os.environ, MASTER_PORT=str(20000 + os.getpid() % 20000))
        r = subprocess.run([cli(), "train", "--config", str(path), "--nproc", str(nproc), "--set", "run.threads=1"],
                           capture_output=True, text=True, timeout=300, env=env)
        if nproc == 2 and "no distributed support" in r.stderr:
            pytest.skip("built without gloo (libgloo-dev)")
        assert r.returncode == 0, r.stderr
        logs[nproc] = [x for x in read_log(tmp_path / f"run{nproc}") if "loss/total" in x]
    assert len(logs[1]) == len(logs[2]) == 3
    for a, b in zip(logs[1], logs[2]):
        for k in ("loss/total", "loss/reproject", "loss/joints3d", "loss/smpl", "loss/discriminator"):
            assert abs(a[k] - b[k]) <= 1e-4 * max(1.0, abs(a[k])), (a["step"], k, a[k], b[k])
    # The updates really changed the loss (so step 2 and 3 compare the all-reduced updates).
    assert logs[1][0]["loss/total"] != logs[1][2]["loss/total"]
    # Only rank 0 wrote: one log line per step.
    assert [x["step"] for x in logs[2]] == [1, 2, 3]
    # The weights after 3 steps equal the one-rank run's (rel 1e-5): an all-reduce that summed
    # instead of averaging would double every update. (Rank 1 holds the same weights by
    # construction -- broadcast start, identical averaged updates -- and writes nothing to compare.)
    one = smplcap.Hmr.load(tmp_path / "run1" / "checkpoints" / "latest.pt").state_dict()
    two = smplcap.Hmr.load(tmp_path / "run2" / "checkpoints" / "latest.pt").state_dict()
    assert one.keys() == two.keys() and len(one) > 100
    for k, v in one.items():
        assert torch.allclose(two[k], v, rtol=1e-5, atol=1e-7), k


def _listening(pids):
    """Local addresses of the TCP sockets the processes `pids` listen on (/proc/net/tcp{,6})."""
    inodes = set()
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
                if link.startswith("socket:["):
                    inodes.add(link[8:-1])
        except OSError:
            pass
    addrs = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            for line in f.readlines()[1:]:
                cols = line.split()
                if cols[3] == "0A" and cols[9] in inodes:  # 0A = LISTEN
                    addrs.add(cols[1])
    return addrs


def _children(pid):
    out = []
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{tid}/children") as f:
                out += [int(c) for c in f.read().split()]
    except OSError:
        pass
    return out


def test_local_ranks_listen_on_loopback_only(sets, tmp_path):
    # `--nproc 2` on one machine: no socket bound to every interface (the TCP store did that).
    cfg = tiny(sets, tmp_path / "run", epochs_adam=0, epochs_sgd=1, steps_per_epoch=12)
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps(cfg))
    import time
    # Gloo's pair sockets listen only while the ranks connect (well under a second), so a 20 ms
    # sampler can miss them: a run where none was seen is repeated (at most 3 runs).
    for attempt in range(3):
        env = dict(os.environ, MASTER_PORT=str(21000 + (os.getpid() + 97 * attempt) % 20000))
        p = subprocess.Popen([cli(), "train", "--config", str(path), "--nproc", "2", "--set", "run.threads=1",
                              "--set", f"run.dir={tmp_path / f'run{attempt}'}"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        seen = set()
        while p.poll() is None:
            seen |= _listening(_children(p.pid))
            time.sleep(0.005)
        out, err = p.communicate()
        if "no distributed support" in err:
            pytest.skip("built without gloo (libgloo-dev)")
        assert p.returncode == 0, err
        if seen:
            break
    loopback = {a for a in seen if a.startswith("0100007F:") or a.startswith("00000000000000000000000001000000:")}
    assert seen, "no listening socket seen: Gloo's pairs listen while the ranks connect"
    assert seen == loopback, f"ranks listened beyond the loopback device: {sorted(seen - loopback)}"


def test_shipped_configs_parse():
    yaml = pytest.importorskip("yaml")
    root = pathlib.Path(__file__).resolve().parents[2] / "configs"
    paper = yaml.safe_load(smplcap.resolve_config(root / "hmr_paper.yaml"))
    assert paper["data"]["batch_size"] == 64 and paper["data"]["mocap_factor"] == 3
    assert paper["optim"]["epochs_adam"] == 50 and paper["optim"]["epochs_sgd"] == 10
    assert paper["optim"]["lr_generator"] == 1e-4 and paper["optim"]["lr_discriminator"] == 1e-5
    assert paper["optim"]["weight_decay"] == 1e-4 and paper["model"]["depth"] == 50
    # w_h is 1 on (Δh in cm)² (docs/training.md "The height term's units"), the paper's others as they are
    assert [paper["loss"][k] for k in ("reproject", "three_d", "height", "adversarial")] == [60, 60, 1, 1]
    assert len(paper["data"]["train"]) == 7 and len(paper["data"]["mocap"]) == 3
    small = yaml.safe_load(smplcap.resolve_config(root / "synthetic_small.yaml", ["run.device=cpu"]))
    assert small["model"]["depth"] == 18 and small["model"]["input_size"] == 128
