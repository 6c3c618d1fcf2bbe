// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Capture results (io::CaptureResult, io/capture_result.h) as motion: turning the weak-perspective
/// camera into metric root motion over the ground plane, and SMPL motion → BVH (SPEC.md §7).
///
/// Frames. The result's `poses` have the global orientation of the camera-aligned model frame
/// (x right, y down, z forward: Eq. 3 projects x, y directly). The world frame of the outputs is that
/// frame turned by 180° about x (y up, z towards the camera, right-handed), shifted so that the
/// floor is y = 0 and the first frame's pelvis is above the origin.
///
/// Up. A camera tilted by a few degrees tilts that frame, and heights far from the root move with
/// it (10° moves a wrist 70 cm from the root by 12 cm). With RootMotionOptions::up "body" (the
/// default) the vertical is estimated from the subject: in every frame where the person stands
/// (both knees within 15° of straight, each leg's hip-to-ankle line within 5° of its rest-pose
/// angle to the plumb line, the ankles-to-neck line within 30° of the camera's up),
/// that line, corrected for the body model's own lean in its rest pose, is a plumb line; their
/// mean is the up direction, and the frame is turned by the smallest rotation taking it to +y
/// (pitch and roll only, the heading stays the camera's). With no standing frame, or with "camera",
/// the camera is taken as level. The floor is then the lowest sole over the sequence along that up.
///
/// Root motion (Eq. 3, x̂ = s·Π(X) + t in crop coordinates, crop_to_image A maps them to pixels):
/// a point X of the model frame lands on pixel u = a·s·X_xy + A·t + b (a = √|det A₂ₓ₂|). A pinhole
/// camera of focal f (pixels) and principal point c (the image centre) gives the same picture for a
/// body at depth Z = f / (a·s) whose model origin sits at T = ((A·t + b − c)·Z/f, Z). The body's
/// size is SMPL's (metres from β), so the translation is metric when the shape is (the height term
/// of Eq. 16 fixes it when the subject's height is known); the focal length is an option (default
/// max(image width, height), about 53° horizontal field of view for a 4:3 frame).
///
/// Example:
/// \code
///   auto result = smplcap::io::read_capture_result("result.h5");
///   smplcap::body::SMPL body("SMPL_NEUTRAL.pkl");
///   smplcap::io::Bvh bvh = smplcap::mocap::capture_result_to_bvh(body, result);
///   smplcap::io::write_bvh(bvh, "motion.bvh");
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"

namespace smplcap::mocap {

/// Loads the body model a result names: `path` if not empty, else r.model, else (or for
/// "<synthetic>") the synthetic model; then check_result_model() (a `path` of another model than
/// the result's is refused).
body::SMPL load_result_model(const io::CaptureResult& r, const std::string& path = "");

/// Refuses `model` for the result `r` when r.model_hash (the capture's body::SMPL::hash()) is
/// recorded and differs from model.hash(): the result's betas and poses mean a body only on its
/// own model (a model scaled to 60 % gives a skeleton 60 % as tall). ConfigError naming `what`,
/// both models and both hashes. A result without a hash (older files) is not checked. Every
/// consumer of a result and a model calls it (world_motion, so BVH export, the motion outputs and
/// the comparison; fuse_results for each input).
void check_result_model(const body::SMPL& model, const io::CaptureResult& r, const std::string& what);

struct RootMotionOptions {
  /// Focal length in pixels of the camera the weak-perspective scale is read through; 0 = max(W, H).
  TORCH_ARG(double, focal) = 0;
  /// Put the floor at y = 0 (lowest sole over the sequence); false keeps the camera height.
  TORCH_ARG(bool, ground) = true;
  /// Move the first frame's pelvis above the origin (x = z = 0).
  TORCH_ARG(bool, center) = true;
  /// The vertical: "body" (estimated from the standing subject, file comment) or "camera" (level).
  TORCH_ARG(std::string, up) = "body";
};

/// A motion in the world frame (y up, metres).
struct WorldMotion {
  at::Tensor poses;   ///< [T, 72] axis-angle, global orientation in the world frame
  /// [1, 10] one shape for the whole motion (one skeleton): with the subject's height known, the
  /// height term's β, i.e. the result's T-pose frame's (so `metric` holds for every frame);
  /// otherwise the mean over frames.
  at::Tensor betas;
  int64_t shape_frame = -1;  ///< the frame whose β is used; -1 = the mean over frames
  at::Tensor transl;  ///< [T, 3] SMPL translation (world)
  at::Tensor joints;  ///< [T, 24, 3] SMPL joints (world)
  at::Tensor keypoints;  ///< [T, 19, 3] LSP-14 + 5 face (world)
  at::Tensor camera_translation;  ///< [T, 3] model origin in the pinhole camera frame (m), T of the file comment
  double focal = 0;   ///< the focal length used (px)
  double floor = 0;   ///< the floor's height in the level camera's up axis before grounding (m)
  bool metric = false;  ///< true when the subject's height was known
  at::Tensor up;        ///< [3] the up direction used, in the level camera frame turned y up (0, 1, 0 = level)
  double tilt_deg = 0;  ///< angle between that up and the camera's (the camera tilt corrected)
  int64_t up_frames = 0;  ///< standing frames the up direction was estimated from (0: camera taken as level)
  double fps = io::kDefaultFps;  ///< the result's frame_rate()
};

/// Root motion of a result (file comment): camera translation from (s, t), the world frame, the floor.
WorldMotion world_motion(const body::SMPL& model, const io::CaptureResult& r, const RootMotionOptions& options = {});

struct BvhExportOptions {
  /// Euler order of the rotation channels (a permutation of XYZ): "ZXY" writes
  /// `Zrotation Xrotation Yrotation`, R = Rz·Rx·Ry.
  TORCH_ARG(std::string, order) = "ZXY";
  /// "cm" or "m".
  TORCH_ARG(std::string, unit) = "cm";
  /// Frames per second (Frame Time = 1 / fps).
  TORCH_ARG(double, fps) = io::kDefaultFps;
  /// Unwrap the Euler angles across frames (geometry::unwrap_euler); false keeps each frame's principal angles.
  TORCH_ARG(bool, unwrap) = true;
};

/// SMPL motion → BVH: the 24 joints with SMPL's names (pelvis, left_hip, ..., right_hand), OFFSETs
/// from the shaped rest joints (parent → child, rest joint 0 → root position channels), the root's
/// position channels = the posed pelvis (SMPL's J₀ + transl), every joint's local rotation as Euler
/// angles; End Sites at the head top (rest-pose keypoint 13), past the toes and the hands.
/// `betas` [1|T, S] (one skeleton: the mean over frames when T rows), `poses` [T, 72], `transl`
/// [T, 3] (or undefined = 0), metres. The BVH's global joint positions equal the SMPL joints of
/// the mean shape (× 100 for cm).
io::Bvh smpl_motion_to_bvh(const body::SMPL& model, const at::Tensor& betas, const at::Tensor& poses,
                           const at::Tensor& transl, const BvhExportOptions& options = {});

/// A capture result as BVH: world_motion(), then smpl_motion_to_bvh() at the result's frame_rate()
/// (its fps, or io::kDefaultFps when unknown; `options.fps` is ignored).
io::Bvh capture_result_to_bvh(const body::SMPL& model, const io::CaptureResult& r, BvhExportOptions options = {},
                              const RootMotionOptions& root = {});
/// capture_result_to_bvh() written to `path` atomically with `text`'s decimals (default 6: µm in
/// cm files); returns what was written. What `smplcap bvh`, Python's smplcap.bvh and motion.bvh use.
io::Bvh write_result_bvh(const body::SMPL& model, const io::CaptureResult& r, const std::string& path,
                         const BvhExportOptions& options = {}, const RootMotionOptions& root = {},
                         const io::BvhWriteOptions& text = io::BvhWriteOptions().precision(6));

/// Metres per unit of a BVH unit name ("cm" → 0.01, "m" → 1, "mm" → 0.001); ConfigError otherwise.
double unit_scale(const std::string& unit);

}  // namespace smplcap::mocap

namespace smplcap::mocap {

/// A pinhole camera on a horizontal circle around the world origin, level or pitched, for synthetic results.
struct SyntheticCameraOptions {
  TORCH_ARG(double, focal) = 1000;     ///< px
  TORCH_ARG(int64_t, width) = 640;
  TORCH_ARG(int64_t, height) = 480;
  TORCH_ARG(double, yaw_deg) = 0;      ///< camera position angle about the world's y axis (0: on +z)
  TORCH_ARG(double, distance) = 4;     ///< m from the world's y axis
  TORCH_ARG(double, camera_height) = 1;  ///< m above the floor y = 0
  TORCH_ARG(double, fps) = 30;
  TORCH_ARG(double, pitch_deg) = 0;    ///< camera tilted down by this angle about its x axis (0: level)
};

/// World→camera rotation [3, 3] of that camera (x_cam = R·(x_world − C), camera y down, z forward).
at::Tensor synthetic_camera_rotation(const SyntheticCameraOptions& camera);

/// The capture result a perfect weak-perspective fit of a world motion would give in that camera
/// (the inverse of world_motion with ground/center off, up to the camera's position): poses with
/// the root in the camera-aligned model frame, cameras (s, t) with depth Z = f/(a·s) of the model
/// origin, crop_to_image = the image's enclosing square, joints/keypoints in the model frame,
/// keypoints_2d by Eq. 3, theta; float64. `poses` [T, 72], `betas` [1|T, 10], `transl` [T, 3] (world, y up, m).
io::CaptureResult synthetic_capture_result(const body::SMPL& model, const at::Tensor& poses, const at::Tensor& betas,
                                      const at::Tensor& transl, const SyntheticCameraOptions& camera = {});

}  // namespace smplcap::mocap
