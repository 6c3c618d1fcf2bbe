// SPDX-License-Identifier: BSD-3-Clause
// smplcap._smplcap.camera: the weak-perspective projection (Eq. 3) and the person crop's boxes and
// transforms (smplcap::camera: camera/projection.h, camera/crop.h).
#include <torch/types.h>

#include "bind.h"
#include "smplcap/camera/crop.h"
#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"

namespace smplcap::python {

void bind_camera(py::module_& m) {
  auto c = m.def_submodule("camera", "Weak-perspective camera (Eq. 3) and the person crop (smplcap::camera).");
  c.def(
      "weak_perspective_project",
      [](py::object pts, py::object cam, const std::string& projection) {
        return camera::weak_perspective_project(to_tensor(pts, "points"), to_tensor(cam, "cam"),
                                                camera::projection_from_name(projection, "weak_perspective_project: projection"));
      },
      py::arg("points"), py::arg("cam"), py::arg("projection") = "paper",
      "points [B,P,3], cam [B,3]=[s,tx,ty] -> [B,P,2]. projection='paper': s*X+t (Eq. 3); 'hmr': s*(X+t).");
  c.def(
      "keypoint_boxes",
      [](const py::object& kp, double min_confidence) {
        return camera::keypoint_boxes(to_tensor(kp, "keypoints"), min_confidence);
      },
      py::arg("keypoints"), py::arg("min_confidence") = 0.05,
      "[N, J, 3] (x px, y px, confidence) → boxes [N, 4] float64 x0, y0, x1, y1 of the points with confidence >\n"
      "min_confidence (not (0, 0)); a frame without one holds the nearest frame's box; NaN rows when none has one.");
  c.def(
      "crop_transforms",
      [](const py::object& boxes, double d, int64_t s) { return camera::crop_transforms(to_tensor(boxes, "boxes"), d, s); },
      py::arg("boxes"), py::arg("target_diagonal") = 0.0, py::arg("crop_size") = 224,
      "Boxes [N, 4] → [N, 2, 3] float64 affine maps from normalised crop coordinates to image pixels (the crop\n"
      "predict() and training make: the box diagonal scaled to target_diagonal px in a crop_size square;\n"
      "target_diagonal 0 = 150/224 of crop_size, SPEC's 150 px at 224 kept as a fraction at any size).");
  c.def("whole_image_crop_to_image", &camera::whole_image_crop_to_image, py::arg("width"), py::arg("height"),
        "The whole image as one square crop (the fallback of results without a crop): [2, 3] float64, side "
        "max(W, H) about ((W - 1)/2, (H - 1)/2).");
  c.def("image_centre", &camera::image_centre, py::arg("width"), py::arg("height"),
        "((W - 1)/2, (H - 1)/2): the image centre in smplcap's pixel convention (pixel j spans [j - 1/2, j + 1/2]).");
  c.def(
      "crop_to_image_points",
      [](const py::object& p, const py::object& A) {
        return camera::crop_to_image_points(to_tensor(p, "points"), to_tensor(A, "crop_to_image"));
      },
      py::arg("points"), py::arg("crop_to_image"),
      "Normalised crop points [N, P, 2] → image pixels with crop_to_image [N, 2, 3].");
  c.def(
      "image_to_crop_points",
      [](const py::object& p, const py::object& A) {
        return camera::image_to_crop_points(to_tensor(p, "points"), to_tensor(A, "crop_to_image"));
      },
      py::arg("points"), py::arg("crop_to_image"), "Image pixels [N, P, 2] → normalised crop coordinates.");
}

}  // namespace smplcap::python
