// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Synthetic training data in the real datasets' formats (`smplcap make-synthetic-data`): the body
/// model (the licence-free synthetic model or a real SMPL file) is posed with sampled plausible
/// poses and shapes, placed at a sampled distance and rotation in front of a pinhole camera,
/// rendered with per-part colours and shading (render/rasterizer.h) over a random background and
/// saved as JPEG; the labels are written in the chosen dataset's own format, so the readers of
/// readers.h load them unchanged. Deterministic for a seed.
///
/// Layouts written under `out_dir`:
/// | format  | labels                                        | images                      |
/// |---------|-----------------------------------------------|-----------------------------|
/// | lsp     | joints.mat (3×14×N, 0 = visible)              | images/im%04d.jpg           |
/// | lsp_ext | joints.mat (14×3×N, 1 = visible)              | images/im%05d.jpg           |
/// | mpii    | annot/train.h5 (stacked-hourglass)            | images/%09d.jpg             |
/// | coco    | annotations/person_keypoints_train2017.json   | train2017/%012d.jpg         |
/// | h36m    | h36m_train.h5 (HMR/SPIN HDF5) + h36m_train.npz (SPIN) | images/S1_Synthetic.cam0_%06d.jpg |
/// | mocap   | mocap.npz (pose [N,72], shape [N,10])         | –                           |
/// | video   | ground_truth.npz (see make_synthetic_video)   | cam0/, cam1/ frame_%06d.jpg |
/// | ipi     | <seq>/motion.bvh, <seq>/subject.json, ground_truth.npz | <seq>/frames/cam0/frame_%06d.jpg |
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "smplcap/body/smpl.h"

namespace smplcap::data {

struct SyntheticDataOptions {
  TORCH_ARG(std::string, format) = "lsp";  ///< lsp, lsp_ext, mpii, coco, h36m, mocap, video, ipi
  TORCH_ARG(int64_t, count) = 100;         ///< samples (frames per camera and sequence for video and ipi)
  TORCH_ARG(int, sequences) = 2;           ///< ipi: sequences, one subject (shape, height) each
  TORCH_ARG(uint64_t, seed) = 0;
  TORCH_ARG(int, width) = 320;              ///< image width (px)
  TORCH_ARG(int, height) = 320;             ///< image height (px)
  TORCH_ARG(double, focal) = 600;           ///< focal length (px)
  TORCH_ARG(double, distance_min) = 3.0;    ///< camera-to-body distance (m), nearest
  TORCH_ARG(double, distance_max) = 5.5;    ///< camera-to-body distance (m), farthest
  TORCH_ARG(int, jpeg_quality) = 92;
  /// video: the OpenPose JSON written beside each camera's frames (openpose_cam<c>/), made
  /// detector-like: Gaussian noise of this standard deviation (px) on every visible joint, ...
  TORCH_ARG(double, keypoint_noise) = 0;
  /// ... this fraction of the visible joints dropped (0, 0, 0), ...
  TORCH_ARG(double, keypoint_drop) = 0;
  /// ... and this fraction of the frames with left and right swapped (a detector's typical flip).
  TORCH_ARG(double, keypoint_swap) = 0;
  /// ipi: "random" (smooth motion through sampled key poses, a sideways sway), "arm_raise" (the
  /// paper's Section 3 task, arm_raise_motion(): T-pose, then the right arm raised laterally three
  /// times slowly and once fast; plain background; frames scaled to `count`) or "arm_raise_fast"
  /// (the same with every raise fast, the paper's speed task), or one of complex_motion()'s
  /// (crossing_arms, kneel, jump, walk: the paper's complex tasks; the lowest point of the body
  /// touches the floor in every frame, but in a jump's flight).
  TORCH_ARG(std::string, motion) = "random";
  /// ipi: the subject moved from the cameras' centre point by this much (m) along the subject's
  /// left (+x) and front (+z, towards camera 0): the paper's position task (±0.5). The cameras keep
  /// looking at the centre point.
  TORCH_ARG(double, subject_offset_x) = 0;
  TORCH_ARG(double, subject_offset_z) = 0;
  /// ipi: the subject turned about the vertical by this much (degrees; 90 = facing its left, the
  /// paper's orientation task).
  TORCH_ARG(double, subject_yaw_deg) = 0;
  /// ipi: angle between the two cameras about the vertical through the body centre (degrees).
  TORCH_ARG(double, camera_separation_deg) = 40;
  /// ipi: camera 1 pitched down by this much (degrees; 0 = level, as camera 0 always is).
  TORCH_ARG(double, camera_tilt_deg) = 0;
  /// ipi: render a grey tiled floor under the subject (y = 0).
  TORCH_ARG(bool, floor) = false;
};

/// The paper's arm-raise task as SMPL poses [T, 72] (global orientation and legs zero; the body
/// faces +z, y up): a T-pose for the first 30·T/264 frames (at least 20, i.e. 2/3 s at 30 fps),
/// both arms lowered, the right arm raised laterally from the side to 20° above horizontal and back
/// three times (2 s each at T = 264), once fast (0.8 s), then rest. `fast`: all four raises fast
/// (0.8 s each at T = 264), then rest. T ≥ 60.
at::Tensor arm_raise_motion(int64_t T, bool fast = false);

/// The paper's complex tasks (Section 3.3.4) as scripted SMPL motions, each starting like the arm
/// raise (the T-pose held, then the arms lowered; the body facing +z, y up). `name`:
/// - "crossing_arms": three times, the arms brought in front of the chest and crossed (1 s), held
///   (1 s) and lowered (1 s);
/// - "kneel": down on the left knee with the right foot flat and the right hand reaching for it, as
///   to tie a shoe (1 s down, 2 s there, 1 s up);
/// - "jump": two jumps with both feet (a squat, 0.4 s in the air, up to 20 cm, a landing squat);
/// - "walk": walking forward (+z) 1.2 m at 0.6 m/s, turning round in place (0.8 s), walking back,
///   turning again; the arms swing.
/// All times at T = 264 (8.8 s at 30 fps), scaled with T. `pose` [T, 72] (the root's turn about y in
/// it), `path` [T, 3] the root's horizontal path (y = 0; m), `lift` [T] the height of the lowest
/// point above the floor (m; > 0 only in a jump's flight). T ≥ 60.
struct ScriptedMotion {
  at::Tensor pose, path, lift;
};
ScriptedMotion complex_motion(const std::string& name, int64_t T);

/// The names complex_motion takes.
const std::vector<std::string>& complex_motions();

/// Samples `n` plausible SMPL body poses [n, 72] (global orientation zero): per-joint ranges that
/// keep limbs in natural bends, arms between T-pose and down.
at::Tensor sample_plausible_poses(int64_t n, std::mt19937_64& rng);

/// Writes a synthetic set (table above); returns the path of the label file the readers take.
/// Logs progress. ConfigError for an unknown format or count < 1.
std::string make_synthetic_data(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& options);

/// Video sequence for the refinement and the demo: frame 0 is the T-pose, then a smooth motion
/// through sampled key poses; two cameras (frontal and 40° to the side). ground_truth.npz keys:
/// pose [T,72], betas [T,10], transl [T,3] (world = camera 0 frame), height [1] (f_h(β), m),
/// joints3d [2,T,19,3] (each camera's frame, m), keypoints2d [2,T,19,3] (px, visibility),
/// K [2,3,3], R [2,3,3], t [2,3] (x_cam = R·x_world + t), fps [1]. Beside the frames
/// (cam<c>/frame_<6 digits>.jpg), openpose_cam<c>/frame_<12 digits>_keypoints.json holds the
/// ground-truth 2D keypoints as BODY_25 OpenPose files (confidence 0.9 where visible; head top has
/// no BODY_25 joint), corrupted as keypoint_noise/_drop/_swap say, so `smplcap capture cam0
/// --keypoints openpose_cam0` runs on it directly.
std::string make_synthetic_video(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& options);

/// An iPi-style set (docs/datasets.md) that read_ipi reads back: `sequences` subjects, each with
/// its own betas and a motion of `count` frames (options.motion; feet on the floor y = 0) seen by
/// two cameras, frontal and camera_separation_deg to the side (camera 1 pitched down by
/// camera_tilt_deg), looking at the body centre from (distance_min + distance_max)/2. The 3D labels are SMPL's kinematic joints.
/// The BVH (cm, y up) has iPi joint names (Hip, LThigh, LShin, LFoot, LToe, LowerSpine,
/// MiddleSpine, Chest, Neck, Head, L/RClavicle, L/RShoulder, L/RForearm, L/RHand) for the SMPL
/// joints, offsets = shaped rest joints minus their parent, Euler angles of SMPL's local rotations
/// (root YXZ with position channels, the others ZXY, 6 decimals); End Sites at the toes, the hand
/// joints and the rest-pose head-top keypoint (head top). subject.json: height_m = f_h(β)
/// (SMPL::height), first_frame = 1 (ffmpeg's numbering), the cameras' K, R, t, width, height.
/// Returns the root folder. ground_truth.npz at the root, in read_ipi's sample order (sequence,
/// camera, frame): keypoints3d [N,19,4] (camera frame, m), keypoints2d [N,19,3]; per sequence:
/// pose [S,T,72], betas [S,10], transl [S,T,3] (world = BVH frame in m), height [S];
/// R [S,2,3,3], t [S,2,3], K [2,3,3].
std::string make_synthetic_ipi(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& options);

}  // namespace smplcap::data
