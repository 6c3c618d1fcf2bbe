// SPDX-License-Identifier: BSD-3-Clause
// Python bindings of smplcap::nets: the generator (Hmr), the discriminators, Θ helpers, state dicts
// and checkpoints. Modules are held by shared_ptr (as the C++ ModuleHolder does): parameters are the
// very tensors the C++ side uses, so torch.optim and autograd work on them from Python.
#include <torch/torch.h>

#include <optional>
#include <sstream>
#include <tuple>

#include <torch/csrc/autograd/python_variable.h>

#include "bind.h"
#include "smplcap/body/smpl.h"
#include "smplcap/core/error.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/nets/prediction_io.h"
#include "smplcap/nets/theta.h"
#include "smplcap/nets/weights.h"

namespace smplcap::python {

namespace {
using namespace smplcap::nets;

/// "smplcap::nets::BottleneckImpl" / "torch::nn::Conv2d(3, 64, ...)" → ("Bottleneck", "") /
/// ("Conv2d", "3, 64, ..."): how a C++ module prints, in torchvision's repr form.
std::pair<std::string, std::string> python_module_repr(const torch::nn::Module& m) {
  std::ostringstream os;
  m.pretty_print(os);
  std::string text = os.str(), args;
  const auto open = text.find('(');
  if (open != std::string::npos && text.back() == ')') {
    args = text.substr(open + 1, text.size() - open - 2);
    text = text.substr(0, open);
  }
  const auto colon = text.rfind("::");
  if (colon != std::string::npos) text = text.substr(colon + 2);
  if (text.size() > 4 && text.compare(text.size() - 4, 4, "Impl") == 0) text.resize(text.size() - 4);
  return {text, args};
}

template <typename M>
void bind_module_common(py::class_<M, std::shared_ptr<M>>& c) {
  c.def("parameters", [](M& m) { return m.parameters(); }, "All parameters (the live tensors), for torch.optim.")
      .def("named_parameters",
           [](M& m) {
             std::map<std::string, at::Tensor> d;
             for (const auto& p : m.named_parameters()) d[p.key()] = p.value();
             return d;
           },
           "Parameters by dotted name.")
      .def("_named_parameters_ordered",
           [](M& m) {
             std::vector<std::pair<std::string, at::Tensor>> v;
             for (const auto& p : m.named_parameters()) v.emplace_back(p.key(), p.value());
             return v;
           },
           "(name, tensor) pairs in registration order (the torch.nn.Module wrapper registers these).")
      .def("_named_buffers_ordered",
           [](M& m) {
             std::vector<std::pair<std::string, at::Tensor>> v;
             for (const auto& p : m.named_buffers()) v.emplace_back(p.key(), p.value());
             return v;
           },
           "(name, tensor) pairs of the buffers in registration order.")
      .def("_module_tree",
           [](M& m) {
             std::vector<std::tuple<std::string, std::string, std::string>> v;
             for (const auto& item : m.named_modules("", /*include_self=*/false)) {
               auto [type, args] = python_module_repr(*item.value());
               v.emplace_back(item.key(), type, args);
             }
             return v;
           },
           "(dotted name, type name, arguments) of every submodule in registration order (the torch.nn.Module "
           "wrapper prints these).")
      .def("_clone", [](const M& m) { return std::dynamic_pointer_cast<M>(m.clone()); },
           "A deep copy (torch::nn::Cloneable::clone).")
      .def("state_dict", [](M& m) { return module_state_dict(m); },
           "Parameters and buffers by dotted name (torchvision-style names).")
      .def("load_state_dict",
           [](M& m, const StateDict& d, bool strict) { return load_state_dict(m, d, strict, {}, "state dict"); },
           py::arg("state_dict"), py::arg("strict") = true,
           "Copies tensors in by name; FormatError on missing/unexpected keys (strict) or wrong shapes.")
      .def("train", [](M& m, bool mode) -> M& { m.train(mode); return m; }, py::arg("mode") = true,
           py::return_value_policy::reference_internal)
      .def("eval", [](M& m) -> M& { m.eval(); return m; }, py::return_value_policy::reference_internal)
      .def_property_readonly("training", [](const M& m) { return m.is_training(); })
      .def("requires_grad_",
           [](M& m, bool flag) -> M& {
             for (auto& p : m.parameters()) p.requires_grad_(flag);
             return m;
           },
           py::arg("requires_grad") = true, py::return_value_policy::reference_internal)
      .def("zero_grad", [](M& m) { m.zero_grad(); });
}

py::dict prediction_to_dict(const Prediction& p) {
  py::dict d;
  auto put = [&](const char* k, const at::Tensor& t) { d[k] = t.defined() ? py::cast(t) : py::none(); };
  put("theta", p.theta);
  put("cam", p.cam);
  put("pose", p.pose);
  put("betas", p.betas);
  put("joints", p.joints);
  put("keypoints3d", p.keypoints3d);
  put("keypoints_crop", p.keypoints_crop);
  put("keypoints2d", p.keypoints2d);
  put("vertices", p.vertices);
  put("crops", p.crops);
  put("crop_center", p.crop_center);
  put("crop_scale", p.crop_scale);
  put("crop_to_image", p.crop_to_image);
  return d;
}

std::vector<at::Tensor> as_tensor_list(const py::object& obj, const char* name) {
  std::vector<at::Tensor> out;
  if (obj.is_none()) return out;
  if (THPVariable_Check(obj.ptr())) {
    auto t = THPVariable_Unpack(obj.ptr());
    if (t.dim() == 4 || (t.dim() == 2 && std::string(name) == "boxes") || (t.dim() == 3 && std::string(name) == "keypoints")) {
      for (int64_t i = 0; i < t.size(0); ++i) out.push_back(t[i]);
      return out;
    }
    out.push_back(t);
    return out;
  }
  if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
    for (auto h : obj) out.push_back(to_tensor(h, name));
    return out;
  }
  auto t = to_tensor(obj, name);
  if (t.dim() == 4 || (t.dim() == 2 && std::string(name) == "boxes") || (t.dim() == 3 && std::string(name) == "keypoints")) {
    for (int64_t i = 0; i < t.size(0); ++i) out.push_back(t[i]);
  } else {
    out.push_back(t);
  }
  return out;
}
}  // namespace

void bind_nets(py::module_& m) {
  m.attr("THETA_DIM") = camera::kThetaDim;
  m.def(
      "write_prediction",
      [](py::object pred, const std::string& base, int64_t index, const std::string& image) {
        // Hmr.predict's result (smplcap.Prediction, or anything with its attributes / keys).
        auto get = [&](const char* k) -> at::Tensor {
          py::object v = py::hasattr(pred, k) ? pred.attr(k) : py::object(pred[py::str(k)]);
          return v.is_none() ? at::Tensor() : to_tensor(v, k);
        };
        Prediction p;
        p.theta = get("theta"), p.cam = get("cam"), p.pose = get("pose"), p.betas = get("betas");
        p.joints = get("joints"), p.keypoints3d = get("keypoints3d"), p.keypoints2d = get("keypoints2d");
        p.vertices = get("vertices"), p.crop_center = get("crop_center"), p.crop_scale = get("crop_scale");
        p.crop_to_image = get("crop_to_image");
        write_prediction(p, index, base, image);
      },
      py::arg("prediction"), py::arg("base"), py::arg("index") = 0, py::arg("image") = "",
      "Writes sample `index` of Hmr.predict's result to <base>_smpl.json and <base>_smpl.h5 (atomically).");
  m.def("theta_cam", &camera::theta_cam, py::arg("theta"), "Θ [B, 85] → camera [B, 3] = s, tx, ty (a view).");
  m.def("theta_pose", &camera::theta_pose, py::arg("theta"), "Θ [B, 85] → pose [B, 72] (a view).");
  m.def("theta_global_orient", &camera::theta_global_orient, py::arg("theta"), "Θ [B, 85] → [B, 3] (a view).");
  m.def("theta_body_pose", &camera::theta_body_pose, py::arg("theta"), "Θ [B, 85] → [B, 69] (a view).");
  m.def("theta_betas", &camera::theta_betas, py::arg("theta"), "Θ [B, 85] → betas [B, 10] (a view).");
  m.def("make_theta", &camera::make_theta, py::arg("cam"), py::arg("pose"), py::arg("betas"),
        "cam [B, 3], pose [B, 72], betas [B, 10] → Θ [B, 85].");

  m.def("load_mean_theta", &load_mean_theta, py::arg("path") = "",
        "Mean Θ [85] from SPIN's smpl_mean_params.npz or HMR's neutral_smpl_mean_params.h5; '' = the default.");
  m.def("read_state_dict", &read_state_dict, py::arg("path"),
        "Reads a state dict (torch.save .pth zip, .npz, or a torch archive) without running pickle code.");
  m.def("save_state_dict", &save_state_dict, py::arg("path"), py::arg("state_dict"), "Writes .npz or a torch archive.");

  py::class_<HmrImpl, std::shared_ptr<HmrImpl>> hmr(m, "Hmr", R"doc(The HMR-style generator: ResNet encoder → 3-iteration regressor.

Hmr(depth=50, encoder_weights=None, mean_params=None, input_size=224, iterations=3, fused_inference=True)
  encoder_weights: a torchvision state dict file (.pth as torch.save writes it, or .npz).
  mean_params: SPIN's smpl_mean_params.npz or HMR's .h5; None = s=0.9, global rotation π about x.
encode(x): x [B,3,H,W] float RGB normalised with the ImageNet mean/std → Z [B, 2048].
decode(z) → Θ [B, 85] in HMR's order [s, tx, ty | global_orient | body_pose | betas].)doc");
  hmr.def(py::init([](int64_t depth, py::object encoder_weights, py::object mean_params,
                      int64_t input_size, int64_t iterations, bool fused_inference) {
            HmrOptions o;
            o.depth(depth).input_size(input_size).iterations(iterations).fused_inference(fused_inference);
            if (!encoder_weights.is_none()) o.encoder_weights(py::str(encoder_weights));
            if (!mean_params.is_none()) o.mean_params(py::str(mean_params));
            py::gil_scoped_release nogil;
            return std::make_shared<HmrImpl>(o);
          }),
          py::arg("depth") = 50, py::arg("encoder_weights") = py::none(), py::arg("mean_params") = py::none(),
          py::arg("input_size") = 224, py::arg("iterations") = 3, py::arg("fused_inference") = true)
      .def_static("load", [](const std::string& path) { return HmrImpl::load(path); }, py::arg("checkpoint"),
                  "Creates an Hmr from a checkpoint file.")
      .def_property_readonly(
          "trained_on",
          [](const HmrImpl& h) {
            py::dict d;
            d["known"] = h.trained_on.known;
            d["checkpoint"] = fs_str(h.trained_on.checkpoint);
            d["body_model"] = fs_str(h.trained_on.body_model);
            d["body_model_hash"] = h.trained_on.body_model_hash;
            d["synthetic_renders_only"] = h.trained_on.synthetic_renders_only;
            return d;
          },
          "What the checkpoint says it was trained on (nets::TrainingRecord): known, checkpoint, body_model,\n"
          "body_model_hash (SMPL.hash), synthetic_renders_only. known=False for a network built in memory.")
      .def("encode", [](HmrImpl& h, const at::Tensor& x) { return h.encode(x); }, py::arg("x"),
           "x [B, 3, H, W] (ImageNet-normalised RGB) → Z [B, F]. In eval mode under torch.no_grad(), runs the "
           "batch-norm-folded channels-last encoder.")
      .def("decode",
           [](HmrImpl& h, const at::Tensor& z, py::object init, bool all_iterations) -> py::object {
             auto out = h.decode(z, to_tensor(init, "init"));
             if (all_iterations) return py::cast(out.thetas);
             return py::cast(out.theta);
           },
           py::arg("z"), py::arg("init") = py::none(), py::arg("all_iterations") = false,
           "Z [B, F] → Θ [B, 85] (or the list of every iteration's Θ).")
      .def("forward", [](HmrImpl& h, const at::Tensor& x) { return h.forward(x); }, py::arg("x"))
      .def("__call__", [](HmrImpl& h, const at::Tensor& x) { return h.forward(x); }, py::arg("x"))
      .def(
          "predict",
          [](HmrImpl& h, py::object images, py::object boxes, py::object keypoints, py::object smpl, bool vertices) {
            auto imgs = as_tensor_list(images, "images");
            std::vector<PersonHint> hints;
            if (!boxes.is_none()) {
              for (auto& b : as_tensor_list(boxes, "boxes")) {
                PersonHint p;
                p.box = b;
                hints.push_back(p);
              }
            } else if (!keypoints.is_none()) {
              for (auto& k : as_tensor_list(keypoints, "keypoints")) hints.push_back(PersonHint::from_keypoints(k));
            } else {
              throw ConfigError("predict() needs boxes=... or keypoints=...");
            }
            std::optional<body::SMPL> model;
            if (!smpl.is_none()) model.emplace(unwrap_native(smpl).cast<const body::SMPL&>());
            Prediction p;
            {
              py::gil_scoped_release nogil;
              p = h.predict(imgs, hints, PredictOptions().smpl(model ? &*model : nullptr).vertices(vertices));
            }
            return prediction_to_dict(p);
          },
          py::arg("images"), py::arg("boxes") = py::none(), py::arg("keypoints") = py::none(), py::arg("smpl") = py::none(),
          py::arg("vertices") = false,
          R"doc(Single-image inference (SPEC §5). images: a list of uint8 HxWx3 RGB arrays (smplcap.io.read_image) or float
3xHxW RGB tensors in [0, 1]; boxes: [x0, y0, x1, y1] per image, or keypoints: [J, 2|3] per image (pixels).
With smpl (an smplcap.SMPL) also returns joints, keypoints3d, keypoints2d (image pixels), vertices.)doc")
      .def("crop_image", [](const HmrImpl& h, const at::Tensor& image, const at::Tensor& box) {
             PersonHint p;
             p.box = box;
             auto crop = h.crop_image(image, p);
             return py::make_tuple(crop.image, crop.center, crop.scale);
           }, py::arg("image"), py::arg("box"),
           "The network input for one image and box [4] (image pixels), at the network's input size: "
           "(crop [3,S,S], centre [2], scale).")
      .def("load_encoder_weights", &HmrImpl::load_encoder_weights, py::arg("path"))
      .def_property_readonly("depth", [](const HmrImpl& h) { return h.options.depth(); })
      .def_property_readonly("input_size", [](const HmrImpl& h) { return h.options.input_size(); })
      .def_property_readonly("iterations", [](const HmrImpl& h) { return h.options.iterations(); })
      .def_property_readonly("feature_dim", [](const HmrImpl& h) { return h.encoder->feature_dim(); })
      .def_property_readonly("flops_per_image", [](const HmrImpl& h) { return h.encoder->flops_per_image(); })
      .def_property_readonly("mean_theta", [](const HmrImpl& h) { return h.regressor->mean_theta; })
      .def("__repr__", [](const HmrImpl& h) {
        return str("Hmr(depth=", h.options.depth(), ", input_size=", h.options.input_size(),
                   ", iterations=", h.options.iterations(), ", training=", h.is_training() ? "True" : "False", ")");
      });
  bind_module_common(hmr);

  py::class_<DiscriminatorImpl, std::shared_ptr<DiscriminatorImpl>> disc(m, "Discriminator",
      R"doc(The K+2 discriminators (SPEC §4): 23 per-joint heads on a shared 9→32→32 trunk, the all-joints
736→1024→1024→1 head and the shape 10→10→5→1 head. Outputs [B, 25] = [per-joint | all-joints | shape].)doc");
  disc.def(py::init([](int64_t num_joints, int64_t num_betas, bool sigmoid) {
             return std::make_shared<DiscriminatorImpl>(
                 DiscriminatorOptions().num_joints(num_joints).num_betas(num_betas).sigmoid(sigmoid));
           }),
           py::arg("num_joints") = 23, py::arg("num_betas") = 10, py::arg("sigmoid") = true)
      .def("forward", &DiscriminatorImpl::forward, py::arg("body_pose"), py::arg("betas"),
           "body_pose [B, 23, 3, 3] rotations or [B, 69] axis-angle, betas [B, 10] → [B, 25].")
      .def("__call__", &DiscriminatorImpl::forward, py::arg("body_pose"), py::arg("betas"))
      .def("forward_theta", &DiscriminatorImpl::forward_theta, py::arg("theta"), "Θ [B, 85] → [B, 25].")
      .def_property_readonly("num_outputs", &DiscriminatorImpl::num_outputs)
      .def("_options_repr", [](const DiscriminatorImpl& d) {
        return str("num_joints=", d.options.num_joints(), ", num_betas=", d.options.num_betas(),
                   ", sigmoid=", d.options.sigmoid() ? "True" : "False");
      })
      .def("__repr__", [](const DiscriminatorImpl& d) {
        return str("Discriminator(num_joints=", d.options.num_joints(), ", sigmoid=", d.options.sigmoid() ? "True" : "False", ")");
      });
  bind_module_common(disc);

  m.def("_save_checkpoint",
        [](const std::string& path, py::object hmr, py::object disc, int64_t epoch, int64_t step) {
          const auto& h = unwrap_native(hmr).cast<const HmrImpl&>();
          auto d = unwrap_native(disc).cast<std::shared_ptr<DiscriminatorImpl>>();
          CheckpointMeta meta;
          meta.epoch = epoch;
          meta.step = step;
          save_checkpoint(path, h, d.get(), nullptr, nullptr, meta);
        },
        py::arg("path"), py::arg("hmr"), py::arg("discriminator") = py::none(), py::arg("epoch") = 0,
        py::arg("step") = 0, "smplcap.save_checkpoint's native half (nets::save_checkpoint).");
  m.def("_load_checkpoint",
        [](const std::string& path, py::object hmr, py::object disc) {
          auto& h = unwrap_native(hmr).cast<HmrImpl&>();
          auto d = unwrap_native(disc).cast<std::shared_ptr<DiscriminatorImpl>>();
          auto info = load_checkpoint(path, h, d.get());
          py::dict out;
          out["version"] = info.version;
          out["epoch"] = info.meta.epoch;
          out["step"] = info.meta.step;
          return out;
        },
        py::arg("path"), py::arg("hmr"), py::arg("discriminator") = py::none(),
        "smplcap.load_checkpoint's native half: loads into existing networks (shapes checked).");
  m.attr("CHECKPOINT_VERSION") = kCheckpointVersion;
}

}  // namespace smplcap::python
