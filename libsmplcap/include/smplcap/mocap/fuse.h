// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Multi-view fusion (SPEC.md §6, paper Section 2.3.2): results of one performance seen by several
/// synchronised cameras merged into one by averaging the per-frame pose parameters with weights
/// (0.5 / 0.5 in the paper). Rotations are averaged as rotations, not as axis-angle vectors: the
/// weighted chordal L2 mean R̄ = argmin_R Σ_k w_k‖R − R_k‖²_F, i.e. the projection of Σ_k w_k R_k
/// onto SO(3) by SVD (Hartley et al., "Rotation averaging", 2013). The body joints' local rotations
/// do not depend on the camera; the root orientation does, so each camera's root is first turned
/// into the reference camera's frame: R₀ᵏ → R_ref,k · R₀ᵏ with R_ref,k = R_ref · R_kᵀ from given
/// world→camera rotations, or estimated from the results as the chordal mean over frames of
/// R₀^ref(t) · R₀ᵏ(t)ᵀ. Shapes are averaged with the same weights; the weak-perspective camera and
/// the image metadata are the reference camera's, and so is everything else the result carries
/// (the single-frame `*_init` fit, detections, crop transforms, loss curves, fps, version) over
/// the fused frames, so a fused file keeps every field a capture writes.
///
/// Example:
/// \code
///   auto a = smplcap::io::read_capture_result("left.h5"), b = smplcap::io::read_capture_result("right.h5");
///   auto fused = smplcap::mocap::fuse_results(body, {a, b}, smplcap::mocap::FuseOptions().weights({0.5, 0.5})).result;
///   smplcap::io::write_capture_result("fused.h5", fused);
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/io/capture_result.h"

namespace smplcap::mocap {

struct FuseOptions {
  /// One weight per result (normalised); empty = equal weights.
  TORCH_ARG(std::vector<double>, weights) = {};
  /// Index of the reference camera (its frame, camera and metadata are kept).
  TORCH_ARG(int64_t, reference) = 0;
  /// Per result: frame t of the reference is frame t + offset of that result (0 for the reference);
  /// empty = synchronised. The fused result covers the frames all results have.
  TORCH_ARG(std::vector<int64_t>, frame_offsets) = {};
  /// World→camera rotations [K, 3, 3] of the cameras (given extrinsics); undefined = estimate the
  /// relative rotations from the root orientations (relative_rotation).
  TORCH_ARG(at::Tensor, extrinsics) = {};
};

/// The fused result and what fuse_results did to make it.
struct FuseResult {
  io::CaptureResult result;       ///< the fused capture result [n, ...] (the reference's frame and metadata)
  at::Tensor relative_rotations;  ///< [K, 3, 3] camera k → reference camera
  std::vector<double> weights;    ///< normalised weights
  int64_t first_frame = 0;        ///< first reference frame of the fused result
  int64_t num_frames = 0;         ///< n
};

/// Fuses `results` (file comment). theta, poses, betas, joints, keypoints and (with crop_to_image)
/// keypoints_2d of the fused result [n, ...] are recomputed with `model`, float64. ConfigError for
/// fewer than 2 results, bad weights / offsets / extrinsics shapes, or no overlapping frames.
FuseResult fuse_results(const body::SMPL& model, const std::vector<io::CaptureResult>& results,
                        const FuseOptions& options = {});

}  // namespace smplcap::mocap
