// SPDX-License-Identifier: BSD-3-Clause
// smplcap._smplcap.keypoints: MoveNet on libtorch (keypoints/movenet.h); the torch.nn.Module face is
// python/smplcap/keypoints.py.
#include <torch/torch.h>

#include "bind.h"
#include "smplcap/core/error.h"
#include "smplcap/keypoints/graph.h"
#include "smplcap/keypoints/movenet.h"

namespace smplcap::python {

namespace {

keypoints::CropRegion region_of(const std::vector<double>& r) {
  SMPLCAP_CHECK(r.size() == 4, ConfigError, "a crop region is (x0, y0, x1, y1), got ", r.size(), " values");
  return keypoints::CropRegion{r[0], r[1], r[2], r[3]};
}
py::tuple tuple_of(const keypoints::CropRegion& r) { return py::make_tuple(r.x0, r.y0, r.x1, r.y1); }

std::vector<at::Tensor> frame_list(const py::object& frames) {
  if (py::isinstance<py::list>(frames) || py::isinstance<py::tuple>(frames)) {
    std::vector<at::Tensor> out;
    for (const auto& f : frames) out.push_back(to_tensor(f, "frame"));
    return out;
  }
  at::Tensor t = to_tensor(frames, "frames");
  if (t.dim() == 3) return {t};
  auto parts = t.unbind(0);
  return {parts.begin(), parts.end()};
}

}  // namespace

void bind_keypoints(py::module_& parent) {
  auto m = parent.def_submodule("keypoints", "2D keypoints: MoveNet from its TF.js graph files, run on libtorch.");
  using keypoints::MoveNetImpl;
  py::class_<MoveNetImpl, std::shared_ptr<MoveNetImpl>>(m, "_MoveNet", "The native MoveNet (smplcap.keypoints.MoveNet wraps it).")
      .def(py::init([](const std::string& variant, const std::string& models_dir) {
             return std::make_shared<MoveNetImpl>(keypoints::MoveNetOptions().variant(variant).models_dir(models_dir));
           }),
           py::arg("variant") = "lightning", py::arg("models_dir") = "")
      .def_property_readonly("variant", [](const MoveNetImpl& n) { return n.options.variant(); })
      .def_property_readonly("input_size", &MoveNetImpl::input_size)
      .def(
          "forward", [](MoveNetImpl& n, py::object x) { return n.forward(to_tensor(x, "images")); }, py::arg("images"),
          py::call_guard<py::gil_scoped_release>(),
          "[B, S, S, 3] uint8/int RGB -> [B, 1, 17, 3] float32 (y, x, score), COCO-17 order.")
      .def(
          "detect",
          [](MoveNetImpl& n, py::object frames, double min_score, double crop_keypoint_score, bool track, bool search,
             const std::optional<std::vector<double>>& person) {
            auto list = frame_list(frames);
            keypoints::Detections d;
            {
              py::gil_scoped_release release;
              d = n.detect(list, keypoints::DetectOptions()
                                     .min_score(min_score)
                                     .crop_keypoint_score(crop_keypoint_score)
                                     .track(track)
                                     .search(search)
                                     .person(person.value_or(std::vector<double>{})));
            }
            return py::make_tuple(d.keypoints, d.coco, d.crops);
          },
          py::arg("frames"), py::kw_only(), py::arg("min_score") = 0.2, py::arg("crop_keypoint_score") = 0.2,
          py::arg("track") = true, py::arg("search") = true, py::arg("person") = py::none(),
          "MoveNet's recommended inference on frames (list of [H, W, 3] uint8 RGB, or [N, H, W, 3]); the person\n"
          "followed: the largest, or with person=(x, y, w, h) the one in that box (docs/keypoints.md).\n"
          "Returns (keypoints [N, 19, 3] (x px, y px, confidence), coco [N, 17, 3], crops [N, 4] (x0, y0, x1, y1)).")
      .def("__repr__", [](const MoveNetImpl& n) {
        return smplcap::str("MoveNet(variant='", n.options.variant(), "', input_size=", n.input_size(), ")");
      });
  m.def("default_models_dir", &keypoints::default_models_dir,
        "The model cache: $SMPLCAP_MODELS, else ~/.cache/smplcap/models (tools/fetch_models.sh fills it).");
  m.def("movenet_model_path", &keypoints::movenet_model_path, py::arg("variant"), py::arg("models_dir") = "",
        "<models_dir>/movenet-<variant>.json.");
  m.def(
      "coco_to_keypoints",
      [](py::object coco, double min_score) { return keypoints::coco_to_keypoints(to_tensor(coco, "coco"), min_score); },
      py::arg("coco"), py::arg("min_score") = 0.2,
      "COCO-17 [..., 17, 3] (x, y, score) -> the 19 keypoints [..., 19, 3]; neck from the shoulders, head top 0.");
  m.def(
      "crop_and_resize",
      [](py::object image, const std::vector<double>& region, int64_t size) {
        return keypoints::crop_and_resize(to_tensor(image, "image"), region_of(region), size);
      },
      py::arg("image"), py::arg("region"), py::arg("size"),
      "TF's crop_and_resize of [H, W, 3] uint8 through region (x0, y0, x1, y1) (pixel centres of the\n"
      "crop's first/last column and row) to [size, size, 3] float32; 0 outside the image.");
  m.def(
      "letterbox", [](int64_t h, int64_t w) { return tuple_of(MoveNetImpl::letterbox(h, w)); }, py::arg("height"),
      py::arg("width"), "The square crop region (x0, y0, x1, y1) centred on a height x width image.");
  m.def(
      "next_region",
      [](py::object coco, int64_t h, int64_t w, double thr) {
        return tuple_of(MoveNetImpl::next_region(to_tensor(coco, "coco"), h, w, thr));
      },
      py::arg("coco"), py::arg("height"), py::arg("width"), py::arg("crop_keypoint_score") = 0.2,
      "The next frame's crop region from keypoints [17, 3] (x px, y px, score) (MoveNet's tutorial).");
  m.attr("SUPPORTED_OPS") = keypoints::Graph::supported_ops();
}

}  // namespace smplcap::python
