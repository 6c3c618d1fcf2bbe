// SPDX-License-Identifier: BSD-3-Clause
// Python bindings of smplcap::losses as the submodule `losses` (paper Eq. 1–10). Every function takes
// and returns torch tensors with autograd.
#include <torch/types.h>

#include "bind.h"
#include "smplcap/body/smpl.h"
#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"
#include "smplcap/losses/losses.h"

namespace smplcap::python {

void bind_losses(py::module_& root) {
  using namespace smplcap::losses;
  auto m = root.def_submodule("losses", "Training losses, paper Eq. (1)–(10); per-sample unless noted.");
  m.def("reprojection", &reprojection, py::arg("pred"), py::arg("gt"), py::arg("vis"),
        "Eq. 2: pred, gt [B, J, 2], vis [B, J] → [B] = Σ_j v_j |x_j − x̂_j|₁.");
  m.def("joints3d",
        [](const at::Tensor& pred, const at::Tensor& gt, py::object vis, bool align) {
          return joints3d(pred, gt, to_tensor(vis, "vis"), align);
        },
        py::arg("pred"), py::arg("gt"), py::arg("vis") = py::none(), py::arg("align") = true,
        "Eq. 5: pred [B, ≥J, 3], gt [B, J, 3] (LSP order) → [B], after aligning both at the mid-hip.");
  m.def("smpl_params", &smpl_params, py::arg("pred_pose"), py::arg("pred_betas"), py::arg("gt_pose"), py::arg("gt_betas"),
        "Eq. 6: ‖[β; R(θ)] − [β*; R(θ*)]‖² → [B]; poses [B, 72] axis-angle or [B, 24, 3, 3].");
  m.def("height", &height, py::arg("pred"), py::arg("gt"), "Eq. 7: (f_h − h*)² with the difference in cm; pred, gt [B] in metres → [B] in cm².");
  m.def("generator_adversarial", &generator_adversarial, py::arg("d_fake"),
        "Eq. 9: Σ_i (D_i(G(I)) − 1)², [B, 25] → [B].");
  m.def("discriminator_adversarial", &discriminator_adversarial, py::arg("d_real"), py::arg("d_fake"),
        "Eq. 10 summed over discriminators, averaged over each batch → scalar. Detach d_fake's input.");
  m.def("masked_mean",
        [](const at::Tensor& v, py::object mask) { return masked_mean(v, to_tensor(mask, "mask")); },
        py::arg("values"), py::arg("mask") = py::none(), "Σ m·v / max(1, Σ m) → scalar.");

  py::class_<HmrLoss>(m, "HmrLoss", R"doc(Eq. 1 with per-sample masks:
L = w_r·L_reproject + w_3d·(1_3d·L_3d_joints + 1_smpl·L_3d_smpl) + w_a·L_G + w_h·1_height·L_height.
Call with theta [B, 85] and keyword targets; returns a dict of scalar terms and 'total'.)doc")
      .def(py::init([](py::object smpl, double w_reproject, double w_3d, double w_adversarial, double w_height,
                       bool align_pelvis, const std::string& projection) {
             HmrLossOptions o;
             o.weights().reproject = w_reproject;
             o.weights().three_d = w_3d;
             o.weights().adversarial = w_adversarial;
             o.weights().height = w_height;
             o.align_pelvis(align_pelvis);
             o.projection(camera::projection_from_name(projection, "HmrLoss: projection"));
             return HmrLoss(unwrap_native(smpl).cast<const body::SMPL&>(), o);
           }),
           py::arg("smpl"), py::arg("w_reproject") = 60.0, py::arg("w_3d") = 60.0, py::arg("w_adversarial") = 1.0,
           py::arg("w_height") = LossWeights{}.height, py::arg("align_pelvis") = true, py::arg("projection") = "paper")
      .def("__call__",
           [](const HmrLoss& loss, const at::Tensor& theta, py::object keypoints2d, py::object visibility,
              py::object joints3d_, py::object joints3d_visibility, py::object pose, py::object betas,
              py::object height_, py::object has_3d, py::object has_smpl, py::object has_height, py::object d_fake) {
             LossTargets t;
             t.keypoints2d = to_tensor(keypoints2d, "keypoints2d");
             t.visibility = to_tensor(visibility, "visibility");
             t.joints3d = to_tensor(joints3d_, "joints3d");
             t.joints3d_visibility = to_tensor(joints3d_visibility, "joints3d_visibility");
             t.pose = to_tensor(pose, "pose");
             t.betas = to_tensor(betas, "betas");
             t.height = to_tensor(height_, "height");
             t.has_3d = to_tensor(has_3d, "has_3d");
             t.has_smpl = to_tensor(has_smpl, "has_smpl");
             t.has_height = to_tensor(has_height, "has_height");
             auto r = loss(theta, t, to_tensor(d_fake, "d_fake"));
             py::dict d;
             d["reproject"] = r.reproject;
             d["joints3d"] = r.joints3d;
             d["smpl"] = r.smpl;
             d["height"] = r.height;
             d["adversarial"] = r.adversarial;
             d["total"] = r.total;
             return d;
           },
           py::arg("theta"), py::kw_only(), py::arg("keypoints2d") = py::none(), py::arg("visibility") = py::none(),
           py::arg("joints3d") = py::none(), py::arg("joints3d_visibility") = py::none(), py::arg("pose") = py::none(),
           py::arg("betas") = py::none(), py::arg("height") = py::none(), py::arg("has_3d") = py::none(),
           py::arg("has_smpl") = py::none(), py::arg("has_height") = py::none(), py::arg("d_fake") = py::none());
}

}  // namespace smplcap::python
