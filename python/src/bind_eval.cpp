// SPDX-License-Identifier: BSD-3-Clause
#include <torch/types.h>

#include "bind.h"
#include "smplcap/eval/metrics.h"
#include "smplcap/eval/quality.h"

namespace smplcap::python {
namespace {

eval::MetricOptions metric_options(py::object root_joints, py::object mask) {
  eval::MetricOptions o;
  if (!root_joints.is_none()) o.root_joints(root_joints.cast<std::vector<int64_t>>());
  if (!mask.is_none()) o.mask(to_tensor(mask, "mask"));
  return o;
}

}  // namespace

void bind_eval(py::module_& m) {
  auto e = m.def_submodule("eval", "Pose-accuracy metrics: MPJPE, PA-MPJPE, PCK, acceleration error.");
  e.attr("LSP_MID_HIP") = eval::kLspMidHip;
  e.attr("SMPL_PELVIS") = eval::kSmplPelvis;
  e.def(
      "mpjpe",
      [](py::object pred, py::object gt, py::object root_joints, py::object mask) {
        return eval::mpjpe(to_tensor(pred, "pred"), to_tensor(gt, "gt"), metric_options(root_joints, mask));
      },
      py::arg("pred"), py::arg("gt"), py::kw_only(), py::arg("root_joints") = py::none(), py::arg("mask") = py::none(),
      "Mean per-joint position error. pred, gt: [B, J, 3] (or [J, 3]) -> [B] in the input's unit.\n"
      "root_joints: joints whose mean is subtracted first (e.g. smplcap.eval.LSP_MID_HIP); mask: [B, J] weights.");
  e.def(
      "pa_mpjpe",
      [](py::object pred, py::object gt, py::object mask) {
        return eval::pa_mpjpe(to_tensor(pred, "pred"), to_tensor(gt, "gt"), metric_options(py::none(), mask));
      },
      py::arg("pred"), py::arg("gt"), py::kw_only(), py::arg("mask") = py::none(),
      "MPJPE after a per-sample similarity Procrustes alignment (scale, rotation, translation).\n"
      "pred, gt: [B, J, 3] -> [B]; mask [B, J] excludes joints from the error and from the fit.");
  e.def(
      "pck",
      [](py::object pred, py::object gt, py::object vis, double threshold, py::object reference) {
        return eval::pck(to_tensor(pred, "pred"), to_tensor(gt, "gt"), to_tensor(vis, "visibility"), threshold,
                         to_tensor(reference, "reference"));
      },
      py::arg("pred"), py::arg("gt"), py::arg("visibility") = py::none(), py::kw_only(), py::arg("threshold") = 0.5,
      py::arg("reference") = py::none(),
      "Fraction of visible joints within threshold x reference. pred, gt: [B, J, 2]; visibility [B, J];\n"
      "reference [B] (default: the LSP-14 head segment, i.e. PCKh@threshold). Returns [B].");
  e.def(
      "lsp_head_size", [](py::object gt) { return eval::lsp_head_size(to_tensor(gt, "gt")); }, py::arg("gt"),
      "LSP-14 neck-to-head-top length per sample: [B, J>=14, D] -> [B].");
  e.def(
      "accel_error",
      [](py::object pred, py::object gt, py::object valid, py::object frame_index) {
        return eval::accel_error(to_tensor(pred, "pred"), to_tensor(gt, "gt"), to_tensor(valid, "valid"),
                                 to_tensor(frame_index, "frame_index"));
      },
      py::arg("pred"), py::arg("gt"), py::arg("valid") = py::none(), py::kw_only(), py::arg("frame_index") = py::none(),
      "Acceleration error: mean over joints of |a_pred - a_gt|, a_t = x[t-1] - 2x[t] + x[t+1].\n"
      "pred, gt: [T, J, 3] -> [T-2] (entry k is frame k+1); valid [T] masks frames (NaN where invalid);\n"
      "frame_index [T]: entries whose three frames are not one frame apart are NaN too.");
  e.def(
      "finite_mean", [](py::object values) { return eval::finite_mean(to_tensor(values, "values")); },
      py::arg("values"),
      "Mean of the finite entries of values (any shape) as a float; NaN when none is finite (the summary\n"
      "the trainer logs, e.g. of per-sample MPJPE where a sample without ground truth gave NaN).");
  e.def(
      "interior_angle_deg",
      [](py::object a, py::object b, py::object c) {
        return eval::interior_angle_deg(to_tensor(a, "a"), to_tensor(b, "b"), to_tensor(c, "c"));
      },
      py::arg("a"), py::arg("b"), py::arg("c"),
      "The interior angle at b of the path a-b-c in degrees (180 = straight): [..., 2|3] points -> [...];\n"
      "NaN where a segment has zero length.");
  e.def(
      "foot_skating",
      [](py::object pred, py::object reference, py::object frame_index, double contact_height_m,
         double contact_still_m, std::vector<int64_t> ankles) {
        const auto s = eval::foot_skating(
            to_tensor(pred, "pred"), to_tensor(reference, "reference"), to_tensor(frame_index, "frame_index"),
            eval::FootSkatingOptions().contact_height_m(contact_height_m).contact_still_m(contact_still_m).ankles(ankles));
        return py::make_tuple(s.mm_per_frame, s.steps);
      },
      py::arg("pred"), py::arg("reference"), py::arg("frame_index") = py::none(), py::kw_only(),
      py::arg("contact_height_m") = eval::FootSkatingOptions().contact_height_m(),
      py::arg("contact_still_m") = eval::FootSkatingOptions().contact_still_m(),
      py::arg("ankles") = eval::FootSkatingOptions().ankles(),
      "Foot skating: the mean horizontal (x, z) distance pred's ankles move per step (mm/frame) over the steps\n"
      "where the reference's ankle rests (within contact_height_m of its lowest point, moving less than\n"
      "contact_still_m). pred, reference [T, J, 3] m, y up. Returns (mm_per_frame, steps); NaN with no step.");
  e.def(
      "jitter", [](py::object joints, double fps) { return eval::jitter(to_tensor(joints, "joints"), fps); },
      py::arg("joints"), py::arg("fps"),
      "Jitter: the mean norm of the third difference of joints [T, J, 3] times fps^3 (m/s^3); NaN for T < 4.");
  e.def(
      "foot_sliding_mm",
      [](py::object feet, py::object contacts, py::object up) {
        return eval::foot_sliding_mm(to_tensor(feet, "feet"), to_tensor(contacts, "contacts"),
                                     up.is_none() ? at::Tensor() : to_tensor(up, "up"));
      },
      py::arg("feet"), py::arg("contacts"), py::arg("up") = py::none(),
      "Foot sliding: the mean distance perpendicular to up (default +y) a foot moves per step while in contact in\n"
      "both frames, mm/frame. feet [T, F, 3] m, contacts [T, F]; NaN with no such step.");
  e.def(
      "below_floor_fraction",
      [](py::object heights, double below_floor_m) {
        return eval::below_floor_fraction(to_tensor(heights, "heights"), eval::QualityOptions().below_floor_m(below_floor_m));
      },
      py::arg("heights"), py::kw_only(), py::arg("below_floor_m") = eval::QualityOptions().below_floor_m(),
      "The fraction of frames with a foot's height [T, F] (m above the floor) below -below_floor_m.");
}

}  // namespace smplcap::python
