# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.Hmr / Discriminator / SMPL as torch.nn.Modules: nesting, .to(), torch.optim,
state_dict round trips through torch.save, DDP on Gloo, path-likes, deprecated aliases, import."""
import copy
import os
import pathlib
import socket
import subprocess
import sys
import warnings

import pytest
import torch

import smplcap


class UserNet(torch.nn.Module):
    """A user's module holding the generator and the body model: image -> SMPL joints."""

    def __init__(self, model_path):
        super().__init__()
        self.hmr = smplcap.Hmr(depth=18, input_size=64)
        self.body = smplcap.SMPL(model_path)
        self.head = torch.nn.Linear(3, 3)

    def forward(self, x):
        theta = self.hmr(x)
        out = self.body(betas=smplcap.theta_betas(theta), body_pose=smplcap.theta_body_pose(theta),
                        global_orient=smplcap.theta_global_orient(theta))
        return self.head(out.joints)


def test_modules_are_nn_modules(synthetic_model_path):
    hmr, disc, body = smplcap.Hmr(depth=18, input_size=64), smplcap.Discriminator(), smplcap.SMPL(synthetic_model_path)
    for m in (hmr, disc, body):
        assert isinstance(m, torch.nn.Module)
    # Python parameters are the C++ module's tensors themselves (one TensorImpl each).
    native = hmr._native_object()
    names = [n for n, _ in hmr.named_parameters()]
    assert names == [n for n, _ in native._named_parameters_ordered()]
    for (n, p), (_, c) in zip(hmr.named_parameters(), native._named_parameters_ordered()):
        assert p is c and isinstance(p, torch.nn.Parameter)
    assert "encoder.bn1.running_mean" in dict(hmr.named_buffers())
    assert "regressor.mean_theta" in hmr.state_dict()
    assert sum(p.numel() for p in disc.parameters()) == 1807619
    assert {n for n, _ in body.named_buffers()} >= {"v_template", "shapedirs", "posedirs", "J_regressor",
                                                     "lbs_weights", "faces"}
    assert list(body.parameters()) == []
    hmr.eval()
    assert not hmr.training and not native.training
    hmr.train()
    assert native.training


def _outputs(net, x):
    with torch.no_grad():
        return net(x)


def test_nested_float64_optim_state_dict_roundtrip(synthetic_model_path, tmp_path):
    torch.manual_seed(0)
    net = UserNet(synthetic_model_path).to(torch.float64)
    assert net.hmr.encoder.conv1.weight.dtype == torch.float64
    assert net.hmr._native_object().parameters()[0].dtype == torch.float64  # the C++ side sees the move
    assert net.body.v_template.dtype == torch.float64 and net.body.dtype == torch.float64
    x = torch.randn(2, 3, 64, 64, dtype=torch.float64)
    # The SMPL forward after .to() runs in float64 and equals a model loaded in float64 directly, up
    # to the float32 rounding of the arrays it was built from.
    ref_body = smplcap.SMPL(synthetic_model_path, dtype=torch.float64)
    pose = torch.randn(2, 69, dtype=torch.float64) * 0.3
    moved = net.body(body_pose=pose).vertices
    assert moved.dtype == torch.float64 and net.body._native_object().dtype == torch.float64
    assert torch.allclose(moved, ref_body(body_pose=pose).vertices, atol=1e-6)

    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    loss = net(x).pow(2).mean()
    loss.backward()
    assert net.hmr.encoder.conv1.weight.grad is not None
    assert net.hmr.encoder.conv1.weight.grad.abs().sum() > 0
    opt.step()
    after = net.state_dict()
    assert not torch.equal(before["hmr.encoder.conv1.weight"], after["hmr.encoder.conv1.weight"])
    # Batch norm ran in training mode in C++: its running statistics (buffers) moved.
    assert not torch.equal(before["hmr.encoder.bn1.running_mean"], after["hmr.encoder.bn1.running_mean"])

    path = tmp_path / "user.pt"
    torch.save(net.state_dict(), path)
    torch.manual_seed(123)  # a fresh module with other random weights
    fresh = UserNet(synthetic_model_path).to(torch.float64)
    net.eval()
    fresh.eval()
    assert not torch.equal(_outputs(net, x), _outputs(fresh, x))
    fresh.load_state_dict(torch.load(path))
    assert torch.equal(_outputs(net, x), _outputs(fresh, x))
    # SMPL buffers written in place (load_state_dict) rebuild the native model.
    with torch.no_grad():
        fresh.body.v_template.add_(1.0)
    shifted = fresh.body(body_pose=pose).vertices
    assert torch.allclose(shifted, ref_body(body_pose=pose).vertices + 1.0, atol=1e-6)


def test_to_without_set_data_and_deepcopy(synthetic_model_path):
    torch.manual_seed(0)
    hmr = smplcap.Hmr(depth=18, input_size=64).eval()
    x = torch.randn(1, 3, 64, 64)
    ref = _outputs(hmr, x).double()
    torch.__future__.set_overwrite_module_params_on_conversion(True)
    try:
        hmr.to(torch.float64)  # torch replaces the Parameter objects here
    finally:
        torch.__future__.set_overwrite_module_params_on_conversion(False)
    for p, c in zip(hmr.parameters(), hmr._native_object().parameters()):
        assert p is c and p.dtype == torch.float64
    assert torch.allclose(_outputs(hmr, x.double()), ref, atol=1e-4)
    twin = copy.deepcopy(hmr)
    assert twin.encoder.conv1.weight is not hmr.encoder.conv1.weight
    assert torch.equal(_outputs(twin, x.double()), _outputs(hmr, x.double()))
    with pytest.raises(TypeError, match="state_dict"):
        torch.save(hmr, "/dev/null")


def test_path_like_arguments(tmp_path):
    model = tmp_path / "synthetic.h5"
    smplcap.make_synthetic_model(model)
    body = smplcap.SMPL(model)
    assert body.num_vertices > 0
    smplcap.convert_model(model, tmp_path / "m.npz")
    assert torch.equal(smplcap.SMPL(tmp_path / "m.npz").v_template, body.v_template)
    hmr = smplcap.Hmr(depth=18, input_size=64)
    smplcap.save_checkpoint(tmp_path / "ckpt.pt", hmr, epoch=4)
    info = smplcap.load_checkpoint(tmp_path / "ckpt.pt", smplcap.Hmr(depth=18, input_size=64))
    assert (info.epoch, info.version) == (4, smplcap.CHECKPOINT_VERSION)
    assert isinstance(smplcap.Hmr.load(pathlib.Path(tmp_path / "ckpt.pt")), smplcap.Hmr)
    smplcap.save_state_dict(tmp_path / "sd.npz", {"a": torch.ones(2)})
    assert torch.equal(smplcap.read_state_dict(tmp_path / "sd.npz")["a"], torch.ones(2))
    with pytest.raises(OSError, match="missing.h5"):
        smplcap.SMPL(tmp_path / "missing.h5")


def test_no_compatibility_shims_and_crop_at_the_input_size(tmp_path):
    # 0.1 has one name per idea: the old spellings are gone, not deprecated.
    with pytest.raises(TypeError, match="backbone"):
        smplcap.Hmr(backbone="resnet18")
    with pytest.raises(smplcap.ConfigError, match="18, 34 or 50"):
        smplcap.Hmr("resnet18")
    hmr = smplcap.Hmr(depth=18, input_size=64)
    assert not hasattr(hmr, "save") and not hasattr(hmr, "crop") and not hasattr(smplcap, "load_checkpoint_into")
    smplcap.save_checkpoint(tmp_path / "c.pt", hmr)
    loaded = smplcap.Hmr.load(tmp_path / "c.pt")
    assert (loaded.depth, loaded.input_size) == (18, 64)
    img = torch.rand(3, 100, 80)
    crop = loaded.crop_image(img, [10, 10, 60, 90])
    assert crop.image.shape == (3, 64, 64)  # the network's input size, not the 224 px default
    image, center, scale = crop  # a NamedTuple
    assert center.tolist() == pytest.approx([35.0, 50.0])
    p = loaded.predict([img], boxes=[[10, 10, 60, 90]])
    assert p.crops.shape == (1, 3, 64, 64) and p.theta.shape == (1, 85)


def test_errors_name_the_argument_and_dtypes():
    hmr = smplcap.Hmr(depth=18, input_size=64).eval()
    with pytest.raises(smplcap.ConfigError, match=r"images argument is float64 but the network's weights are float32"):
        hmr(torch.zeros(1, 3, 64, 64, dtype=torch.float64))
    with pytest.raises(smplcap.ConfigError, match=r"images argument is uint8.*predict\(\) or crop_image\(\)"):
        hmr.encode(torch.zeros(1, 3, 64, 64, dtype=torch.uint8))
    with pytest.raises(smplcap.ConfigError, match=r"\[B, 3, S, S\]"):
        hmr(torch.zeros(3, 64, 64))


def test_print_shows_the_network_and_smpl_keeps_out_of_state_dict(synthetic_model_path):
    text = repr(smplcap.Hmr(depth=18, input_size=64))
    assert "_Node" not in text
    assert "(encoder): ResNet" in text and "(conv1): Conv2d(3, 64" in text and "(layer1): Sequential" in text
    assert "(regressor): Regressor" in text and "depth=18, input_size=64" in text
    # Every registered module appears, as in torchvision's repr: one line per C++ submodule.
    native = smplcap.Hmr(depth=18, input_size=64)._native_object()
    assert text.count("\n") >= len(native._module_tree())

    class UserNet(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.body = smplcap.SMPL(synthetic_model_path)
            self.head = torch.nn.Linear(3, 1)

    net = UserNet()
    assert set(net.state_dict()) == {"head.weight", "head.bias"}
    net.load_state_dict(UserNet().state_dict())  # the model's arrays come from its file, not the dict
    assert net.body.v_template.shape[1] == 3


def test_import_thread_default():
    code = "import torch, smplcap; print(torch.get_num_threads())"
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    run = lambda pre, e: int(subprocess.run([sys.executable, "-c", pre + code], env=e, check=True,
                                            capture_output=True, text=True).stdout.split()[-1])
    assert run("import torch; torch.set_num_threads(1); ", dict(env, OMP_NUM_THREADS="1")) == 1
    assert run("import torch; torch.set_num_threads(2); ", env) == 2  # the user's choice stays
    assert run("", env) == (os.cpu_count() or 1)  # torch's single-thread default is raised


def _ddp_worker(rank, world, port, model_path, result_dir):
    import torch.distributed as dist
    torch.set_num_threads(1)
    dist.init_process_group("gloo", init_method=f"tcp://127.0.0.1:{port}", rank=rank, world_size=world,
                            timeout=__import__("datetime").timedelta(seconds=60))
    torch.manual_seed(0)
    net = UserNet(model_path).eval()  # eval: batch norm uses running statistics, so shards add up
    init = {k: v.clone() for k, v in net.state_dict().items()}
    if rank == 1:  # rank 0's weights must win (DDP broadcasts them)
        with torch.no_grad():
            net.hmr.encoder.conv1.weight.add_(1.0)
    ddp = torch.nn.parallel.DistributedDataParallel(net)
    g = torch.Generator().manual_seed(7)
    xs = torch.randn(2 * world, 3, 64, 64, generator=g)
    opt = torch.optim.SGD(ddp.parameters(), lr=0.1)
    ddp(xs[2 * rank:2 * rank + 2]).pow(2).mean().backward()
    opt.step()
    torch.save({k: v for k, v in net.state_dict().items()}, os.path.join(result_dir, f"rank{rank}.pt"))
    if rank == 0:
        torch.save(init, os.path.join(result_dir, "init.pt"))
    dist.barrier()
    dist.destroy_process_group()


def test_ddp_two_processes_gloo(synthetic_model_path, tmp_path):
    import torch.multiprocessing as mp
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    ctx = mp.start_processes(_ddp_worker, args=(2, port, synthetic_model_path, str(tmp_path)), nprocs=2,
                             join=False, start_method="spawn")
    import time
    deadline = time.monotonic() + 240
    while not ctx.join(timeout=5):
        if time.monotonic() > deadline:
            for p in ctx.processes:
                p.kill()
            pytest.fail("DDP workers did not finish in 240 s")
    r0, r1 = torch.load(tmp_path / "rank0.pt"), torch.load(tmp_path / "rank1.pt")
    for k in r0:
        assert torch.equal(r0[k], r1[k]), k
    # Reference: one process, the whole batch (mean of the two shard means), one SGD step.
    ref = UserNet(synthetic_model_path).eval()
    ref.load_state_dict(torch.load(tmp_path / "init.pt"))
    xs = torch.randn(4, 3, 64, 64, generator=torch.Generator().manual_seed(7))
    opt = torch.optim.SGD(ref.parameters(), lr=0.1)
    ref(xs).pow(2).mean().backward()
    opt.step()
    moved = 0
    for k, v in ref.state_dict().items():
        assert torch.allclose(r0[k], v, rtol=1e-4, atol=1e-6), k
        moved += int(not torch.equal(v, torch.load(tmp_path / "init.pt")[k]))
    assert moved > 10
