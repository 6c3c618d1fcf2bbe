// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The SMPL body model M(β, θ) (SPEC.md §1): the computation of smplx's `lbs()`, batched, float32 or
/// float64, on any device, with autograd through betas, pose and translation.
///
/// Example:
/// \code
///   smplcap::body::SMPL body("SMPL_NEUTRAL.pkl");
///   smplcap::body::SMPLInput in;                       // (C++17: no designated initialisers)
///   in.betas = torch::zeros({4, 10});
///   in.body_pose = torch::zeros({4, 69});
///   auto out = body.forward(in);
///   out.vertices;   // [4, 6890, 3]
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>
#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

#include <memory>
#include <string>
#include <vector>

#include "smplcap/body/model_data.h"

namespace smplcap::body {

/// Inputs of SMPL::forward. Omitted (undefined) inputs are zeros; the batch size comes from the
/// inputs that are given (all given inputs must agree), or 1 when none is.
struct SMPLInput {
  at::Tensor betas;          ///< [B, S'] with S' ≤ the file's S (missing coefficients are zero)
  at::Tensor body_pose;      ///< [B, 69] or [B, 23, 3] axis-angle, or [B, 23, 3, 3] rotation matrices
  at::Tensor global_orient;  ///< [B, 3] or [B, 1, 3] axis-angle, or [B, 1, 3, 3] / [B, 3, 3] matrices
  at::Tensor transl;         ///< [B, 3]
  /// Full pose instead of body_pose + global_orient: [B, 72], [B, 24, 3] or [B, 24, 3, 3].
  at::Tensor pose;
};

/// What to compute. Joints-only skips skinning all vertices (the training and video losses need
/// joints, not meshes); keypoints are still exact because only the regressor's support vertices
/// are skinned.
struct SMPLOutputOptions {
  TORCH_ARG(bool, vertices) = true;    ///< full mesh [B, N, 3]
  TORCH_ARG(bool, keypoints) = true;   ///< LSP-14 + 5 face points [B, 19, 3]
  TORCH_ARG(bool, transforms) = true;  ///< global joint transforms [B, 24, 4, 4]
};

/// Outputs of SMPL::forward; fields not requested are undefined tensors.
struct SMPLOutput {
  at::Tensor vertices;    ///< [B, N, 3]
  at::Tensor joints;      ///< [B, 24, 3] posed SMPL joints (the kinematic-chain positions)
  at::Tensor keypoints;   ///< [B, 19, 3] LSP-14 + 5 face ("cocoplus")
  at::Tensor transforms;  ///< [B, 24, 4, 4] global rigid transforms, relative to the rest joints
                          ///< (smplx's `A`: x_posed = A · [x_rest; 1] for a point moving rigidly
                          ///< with that joint), translation included
  at::Tensor rot_mats;    ///< [B, 24, 3, 3] per-joint local rotations
  at::Tensor betas;       ///< [B, S] the betas used (zero-padded)
  at::Tensor full_pose;   ///< [B, 24, 3, 3]
};

/// The SMPL model: holds the model buffers converted to one dtype and device.
/// Copying an SMPL object shares the buffers (they are tensors).
class SMPL {
 public:
  /// Loads a model file (.pkl, .npz, .h5). `num_betas` ≤ 0 keeps all of the file's shape
  /// directions; otherwise truncates to that many (as smplx's num_betas does).
  explicit SMPL(const std::string& path, int64_t num_betas = 10,
                c10::ScalarType dtype = c10::kFloat, c10::Device device = c10::kCPU);
  explicit SMPL(const ModelData& data, int64_t num_betas = 10, c10::ScalarType dtype = c10::kFloat,
                c10::Device device = c10::kCPU);

  /// Full forward M(β, θ) + translation.
  SMPLOutput forward(const SMPLInput& input, const SMPLOutputOptions& what = {}) const;
  /// Joints-only path: joints, keypoints and transforms, no full mesh.
  SMPLOutput forward_joints(const SMPLInput& input) const;

  /// Height f_h(β) (SPEC.md §1, Eq. 7/16): vertical extent (max − min y) of the shaped template
  /// in the rest pose, metres. `betas` [B, S'] → [B]. Differentiable.
  at::Tensor height(const at::Tensor& betas) const;

  /// Returns a copy with buffers moved/converted.
  SMPL to(c10::Device device, c10::ScalarType dtype) const;

  int64_t num_vertices() const;
  int64_t num_joints() const;
  int64_t num_betas() const;
  c10::ScalarType dtype() const;
  c10::Device device() const;
  const std::vector<int64_t>& parents() const;
  /// Model buffers (read-only views): v_template [N,3], shapedirs [N,3,S], posedirs [P,3N]
  /// (smplx layout), J_regressor [J,N], lbs_weights [N,J], faces [F,3] int64,
  /// keypoint_regressor [19,N].
  at::Tensor v_template() const;
  at::Tensor shapedirs() const;
  at::Tensor posedirs() const;
  at::Tensor J_regressor() const;
  at::Tensor lbs_weights() const;
  at::Tensor faces() const;
  at::Tensor keypoint_regressor() const;
  /// True when keypoints come from the file's cocoplus regressor, false when from the documented
  /// fallback mapping (see joint_sets.h).
  bool has_keypoint_regressor_from_file() const;
  const std::string& source() const;
  /// The model's identity by content: SHA-256 (64 hex digits) of its arrays one after the other,
  /// each C-contiguous little-endian: v_template, shapedirs[:, :, :kHashedBetas] (a capture
  /// result's betas have 10), posedirs, J_regressor, lbs_weights as float32; faces and parents as
  /// int64; keypoint_regressor as float32. The same for every dtype and device the model is held
  /// in, and for the same arrays read from .pkl, .npz or .h5. Computed once per model (~0.1 s for
  /// SMPL). Capture results store it (io::CaptureResult::model_hash); their consumers compare it.
  const std::string& hash() const;
  /// Shape directions hashed by hash().
  static constexpr int64_t kHashedBetas = 10;

  struct Impl;

 private:
  explicit SMPL(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

}  // namespace smplcap::body
