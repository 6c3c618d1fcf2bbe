// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Export of a capture's motion to animation tools (docs/outputs.md, "Export"): glTF 2.0 binary
/// (mesh, skin, animation), BVH for retargeting (rest pose, bone names, unit, frame rate) and FBX
/// through Blender's own exporter. What `smplcap export` and Python's `smplcap.export` call.
///
/// The motion is world_motion() of the result (y up, metres, the floor at y = 0), optionally
/// resampled to another frame rate: joint rotations by quaternion slerp, the root by linear
/// interpolation, at times k / fps up to the clip's last frame.
///
/// glb: the body mesh of the model (the shaped rest mesh of the motion's β), its skin — 24 joint
/// nodes at the shaped rest joints, inverse bind matrices, SMPL's lbs_weights reduced to the 4
/// largest per vertex and renormalised (glTF's JOINTS_0/WEIGHTS_0; exact for the synthetic model,
/// which has at most 3 non-zero weights per vertex; for an SMPL file the smallest weights of a vertex
/// with more than 4 are dropped) — and one animation: each joint's
/// local rotation (quaternion) and the root's translation, at the clip's rate. SMPL's
/// pose-corrective blend shapes (posedirs) are 207 morph targets whose weights are SMPL's pose
/// feature (R_j − I for joints 1..23, row-major) at every frame, so the skinned vertices are SMPL's
/// at every key (ExportOptions::pose_correctives false leaves them out). Rest pose SMPL's (a T-pose
/// bind pose would change the skinning); metres only.
///
/// BVH for retargeting: rest pose "smpl" (SMPL's rest joints, as smpl_motion_to_bvh) or "tpose"
/// (body::smpl_tpose_rotations(): arms level) with the motion re-expressed so that every world
/// joint position is unchanged — with Q_j the T-pose's global joint rotations, the OFFSETs are
/// Q_parent·(r_j − r_parent) and the local rotations Q_parent·R_j·Q_jᵀ; bone names "smpl" or
/// "mixamo" (body::bone_names()); unit "cm" or "m".
///
/// FBX: the glb written to a temporary folder, imported by Blender in the background
/// (`blender -b --factory-startup --python-expr ...`, its bundled glTF importer) and written by its
/// FBX exporter; the file lands at `path` only when Blender succeeded. Blender is the executable
/// ExportOptions::blender, else $SMPLCAP_BLENDER, else `blender` on PATH; ConfigError saying so when
/// there is none.
///
/// Example:
/// \code
///   auto r = smplcap::io::read_capture_result("out/result.h5");
///   auto body = smplcap::mocap::load_result_model(r);
///   smplcap::mocap::export_result(body, r, "walk.glb");
///   smplcap::mocap::export_result(body, r, "walk_mixamo.bvh",
///       smplcap::mocap::ExportOptions().rest_pose("tpose").naming("mixamo").fps(60));
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <string>

#include "smplcap/body/smpl.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/gltf.h"
#include "smplcap/mocap/motion.h"

namespace smplcap::mocap {

struct ExportOptions {
  /// "glb", "bvh" or "fbx"; "" = from the path's extension.
  TORCH_ARG(std::string, format) = "";
  /// "smpl" (SMPL's rest pose) or "tpose" (arms level; BVH only).
  TORCH_ARG(std::string, rest_pose) = "smpl";
  /// Bone names: "smpl" (pelvis, left_hip, ...) or "mixamo" (mixamorig:Hips, ...).
  TORCH_ARG(std::string, naming) = "smpl";
  /// "cm" or "m"; "" = cm for BVH, m for glb and FBX (glTF is metres: "cm" is refused there).
  TORCH_ARG(std::string, unit) = "";
  /// Frames per second of the file; 0 = the clip's (the result's frame_rate()).
  TORCH_ARG(double, fps) = 0;
  /// BVH: Euler order of the rotation channels.
  TORCH_ARG(std::string, order) = "ZXY";
  /// BVH: decimals of the numbers.
  TORCH_ARG(int, precision) = 6;
  TORCH_ARG(RootMotionOptions, root) = {};
  /// glb/FBX: SMPL's pose-corrective blend shapes as 207 morph targets animated per frame (exact
  /// SMPL vertices at every frame; about 17 MB for SMPL's 6890 vertices). false: linear blend
  /// skinning only (up to about 1 cm off at bent joints), a file of about 0.5 MB.
  TORCH_ARG(bool, pose_correctives) = true;
  /// FBX: the Blender executable ("" = $SMPLCAP_BLENDER, else `blender` on PATH).
  TORCH_ARG(std::string, blender) = "";
};

/// What export_result wrote.
struct ExportSummary {
  std::string path, format;
  int64_t num_frames = 0;
  double fps = 0;
};

/// A motion resampled: `poses` [T, 72] → [T', 72] at `fps_out` (slerp of every joint's rotation,
/// linear `transl` [T, 3]); times k / fps_out for k / fps_out ≤ (T − 1) / fps_in. Same rates: unchanged.
std::pair<at::Tensor, at::Tensor> resample_motion(const at::Tensor& poses, const at::Tensor& transl, double fps_in,
                                                  double fps_out);

/// The retargeting BVH of a motion (file comment): `betas` [1|T, S], `poses` [T, 72], `transl` [T, 3] (m).
/// Options used: rest_pose, naming, unit, fps (the file's Frame Time; the motion is not resampled
/// here), order.
io::Bvh motion_to_retarget_bvh(const body::SMPL& model, const at::Tensor& betas, const at::Tensor& poses,
                               const at::Tensor& transl, double fps, const ExportOptions& options = {});

/// The glTF scene of a motion (file comment) at `fps`. Options used: naming, pose_correctives.
io::GltfScene motion_to_gltf(const body::SMPL& model, const at::Tensor& betas, const at::Tensor& poses,
                             const at::Tensor& transl, double fps, const ExportOptions& options = {});

/// Writes `r`'s motion to `path` in options.format (file comment), atomically. ConfigError naming the
/// option for an unknown format, rest pose, naming or unit, a model without SMPL's 24 joints, a
/// result with no frames; IoError when `path` cannot be written; nothing is left at `path` on error.
ExportSummary export_result(const body::SMPL& model, const io::CaptureResult& r, const std::string& path,
                            const ExportOptions& options = {});

/// The Blender executable export_result would run for FBX ("" when there is none).
std::string find_blender(const std::string& hint = "");

}  // namespace smplcap::mocap
