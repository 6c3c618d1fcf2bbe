// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Google's MoveNet single-person pose detector ("lightning", 192 px; "thunder", 256 px; weights
/// Apache-2.0) run from its TF.js graph files by keypoints::Graph, and the 2D keypoints the rest of
/// smplcap takes (docs/keypoints.md).
///
/// - `forward(images)`: the raw model. [B, S, S, 3] uint8/int RGB (S = input_size()) → [B, 1, 17, 3]
///   float32 (y, x, score); y, x in [0, 1] across the input, COCO-17 order. Equal to TF.js's own
///   execution of the same files (tests/keypoints).
/// - `detect(frames)`: MoveNet's recommended inference on whole frames of any size (TF's MoveNet
///   tutorial, `determine_crop_region`): the first frame (and any frame after one whose torso was
///   not seen) is letterboxed into a square centred on the image (zeros outside); each later frame
///   is cropped around the previous frame's hips, with a half-size of max(1.9 × torso extent,
///   1.2 × body extent) of the keypoints scoring > crop_keypoint_score. The crop is sampled as TF's
///   crop_and_resize (bilinear, corner-aligned, 0 outside) and truncated to int as the tutorial's
///   cast. Results are in image pixels (pixel (i, j) centred at (x, y) = (j, i), camera/crop.h);
///   the model's [0, 1] spans the crop's outer edges. Scores below `min_score` become confidence 0
///   with (x, y) = (0, 0), so a frame with nobody gives zeros, never NaN.
/// - Which person (issue 32): MoveNet single-pose reports one person per crop, the one the network
///   finds most salient, which on a whole frame with several people may be a small one far away.
///   So with `search` on (the default), a frame where nobody is followed yet (the first, or one
///   after the followed person was lost) is searched: the letterbox and 13 square windows (2 × 2
///   of 2/3 the frame's longer side, 3 × 3 of 1/2), each run through the model; every window whose
///   person has a torso (a shoulder and a hip above crop_keypoint_score) and at least 5 such
///   keypoints is a candidate, and the chosen one is re-detected in its own crop
///   (next_region). The choice: the candidate whose keypoint box overlaps `person` (the box the
///   caller names, in the first frame) or the followed person's last box most; without either,
///   the largest keypoint box (box diagonal): the person nearest the camera. Later frames are
///   cropped around the followed person as above, so they stay on that person while the crop
///   does. A person the model never sees as the most salient inside a window (heavily occluded,
///   or under ~1/10 of the frame) is not found. With `search` off, the letterbox alone is used
///   (the tutorial's inference, MoveNet's own pick).
/// - The 19 keypoints (body/joint_sets.h): COCO-17 through body::joint_map("coco"); neck = the
///   shoulders' midpoint with the smaller of their two confidences (0 unless both pass); head top
///   has confidence 0: MoveNet has no such point, and an extrapolation from face and shoulders
///   would bias the 2D loss on a joint the SMPL regressor places differently, while OpenPose input
///   (io/openpose.h) has no head top either, so both 2D sources look the same downstream.
///
/// The model files come from `./dev.sh deps` or `tools/fetch_models.sh` (thunder:
/// `tools/fetch_models.sh --thunder`) into $SMPLCAP_MODELS (default ~/.cache/smplcap/models);
/// without them construction throws an IoError that names that command.
///
/// A MoveNet is a ModuleHolder, i.e. a shared pointer: copies share the graph (which is immutable,
/// so concurrent forwards are safe).
///
/// Example:
/// \code
///   smplcap::keypoints::MoveNet net(smplcap::keypoints::MoveNetOptions().variant("thunder"));
///   at::Tensor raw = net->forward(crops_uint8);           // [B, 256, 256, 3] → [B, 1, 17, 3]
///   auto det = net->detect(frames);                       // frames: N × [H, W, 3] uint8 RGB
///   at::Tensor kp19 = det.keypoints;                      // [N, 19, 3] (x px, y px, confidence)
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include "smplcap/camera/crop.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace smplcap::keypoints {

class Graph;

/// A crop region: image pixel coordinates of the centres of the crop's first and last columns (x0,
/// x1) and rows (y0, y1); crop pixel (r, c) samples the image at (x0 + c·(x1 − x0)/(S − 1),
/// y0 + r·(y1 − y0)/(S − 1)), as TF's crop_and_resize does with the box (y0, x0, y1, x1)/(H−1, W−1).
/// It may extend past the image (zeros there). Regions are square in pixels.
using CropRegion = camera::Box;

/// COCO-17 keypoint order of MoveNet's output (nose, left eye, right eye, left ear, right ear,
/// left/right shoulder, elbow, wrist, hip, knee, ankle; left first).
enum CocoKeypoint : int {
  kNose = 0, kLeftEye, kRightEye, kLeftEar, kRightEar, kLeftShoulder, kRightShoulder, kLeftElbow,
  kRightElbow, kLeftWrist, kRightWrist, kLeftHip, kRightHip, kLeftKnee, kRightKnee, kLeftAnkle, kRightAnkle
};
inline constexpr int kNumCoco = 17;

/// The model cache: $SMPLCAP_MODELS, else ~/.cache/smplcap/models.
std::string default_models_dir();
/// `<dir>/movenet-<variant>.json` (dir "" = default_models_dir()). ConfigError for a variant other
/// than "lightning" or "thunder".
std::string movenet_model_path(const std::string& variant, const std::string& dir = "");

struct MoveNetOptions {
  /// "lightning" (192 px input, faster) or "thunder" (256 px, more accurate).
  TORCH_ARG(std::string, variant) = "lightning";
  /// Folder of movenet-<variant>.{json,bin}; "" = default_models_dir().
  TORCH_ARG(std::string, models_dir) = "";
};

/// Options of detect().
struct DetectOptions {
  /// Keypoints scoring below this get confidence 0 and position (0, 0) in the results.
  TORCH_ARG(double, min_score) = 0.2;
  /// Keypoints that count for the next frame's crop (the tutorial's MIN_CROP_KEYPOINT_SCORE).
  TORCH_ARG(double, crop_keypoint_score) = 0.2;
  /// Crop each frame from the previous frame's keypoints (false: letterbox every frame, for
  /// unrelated images).
  TORCH_ARG(bool, track) = true;
  /// Search frames where nobody is followed yet for every person and choose one (file comment,
  /// "Which person"); false: the letterbox alone (MoveNet's own pick, the tutorial's inference).
  TORCH_ARG(bool, search) = true;
  /// The person to follow: {x, y, w, h}, a box around them in the first frame's pixels (top-left
  /// corner, width, height). Empty: the largest person. ConfigError for another size or w, h ≤ 0.
  TORCH_ARG(std::vector<double>, person) = {};
};

/// detect()'s result for N frames.
struct Detections {
  at::Tensor keypoints;  ///< [N, 19, 3] float32 (x px, y px, confidence); rows below min_score are 0
  at::Tensor coco;       ///< [N, 17, 3] float32 (x px, y px, score) in MoveNet's order, unthresholded
  at::Tensor crops;      ///< [N, 4] float64 (x0, y0, x1, y1): each frame's crop region (see CropRegion)
  /// detect_video's wall seconds reading frames and detecting in them (0 elsewhere).
  double decode_seconds = 0.0, detect_seconds = 0.0;
};

/// One frame's detection (detect_frame()), also the state the next frame's crop is derived from.
struct FrameDetection {
  at::Tensor keypoints;  ///< [19, 3] float32 (x px, y px, confidence), below min_score zero
  at::Tensor coco;       ///< [17, 3] float32 (x px, y px, score), unthresholded; undefined: no frame yet
  CropRegion crop;       ///< the region this frame was cropped with
  int64_t height = 0, width = 0;  ///< the frame's size
  /// The followed person's keypoint box when last seen (or DetectOptions::person before that):
  /// what a search after a loss looks for first.
  std::optional<camera::Box> target;
  /// Whether `target` was seen in a frame (false: it is still the caller's box).
  bool target_seen = false;
};

class MoveNetImpl : public torch::nn::Cloneable<MoveNetImpl> {
 public:
  explicit MoveNetImpl(const MoveNetOptions& options = {});
  /// (Re)loads the graph of options.variant() from options.models_dir().
  void reset() override;
  void pretty_print(std::ostream& stream) const override;

  /// The raw model: [B, S, S, 3] uint8/integer RGB (0–255) → [B, 1, 17, 3] float32 (y, x, score).
  /// ConfigError for another shape. The graph is built for batch 1; images run one after another.
  at::Tensor forward(const at::Tensor& images);

  /// MoveNet's recommended inference on video frames (see the file comment). `frames`: N × [H, W, 3]
  /// uint8 RGB ([H, W] or [H, W, 1] gray is replicated to RGB; [H, W, 4] loses its alpha).
  /// ConfigError for an empty frame or another dtype/shape.
  Detections detect(const std::vector<at::Tensor>& frames, const DetectOptions& options = {});
  /// detect() one frame at a time (videos that do not fit in memory): `previous` is the result for
  /// the frame before (default: none, so the frame is letterboxed). Frames of another size than
  /// the previous one are letterboxed too.
  FrameDetection detect_frame(const at::Tensor& frame, const FrameDetection& previous = {},
                              const DetectOptions& options = {});
  /// detect() on [N, H, W, 3] (or [H, W, 3] for one frame).
  Detections detect(const at::Tensor& frames, const DetectOptions& options = {});

  /// One frame through `region`: [17, 3] (x px, y px, score), unthresholded.
  at::Tensor detect_in_region(const at::Tensor& frame, const CropRegion& region);
  /// The crop region for the frame after one with keypoints `coco` [17, 3] (x px, y px, score) in an
  /// image of `height` × `width` (the tutorial's determine_crop_region; the letterbox when the torso
  /// is not seen).
  static CropRegion next_region(const at::Tensor& coco, int64_t height, int64_t width, double crop_keypoint_score);
  /// The square letterbox of a `height` × `width` image (the tutorial's init_crop_region).
  static CropRegion letterbox(int64_t height, int64_t width);

  /// S: 192 (lightning) or 256 (thunder), from the graph's placeholder.
  int64_t input_size() const { return input_size_; }
  const Graph& graph() const { return *graph_; }

  MoveNetOptions options;

 private:
  FrameDetection detect_frame_impl(const at::Tensor& rgb, const FrameDetection& previous, const DetectOptions& options);

  std::shared_ptr<const Graph> graph_;
  int64_t input_size_ = 0;
};
TORCH_MODULE(MoveNet);

/// Options of detect_video().
struct DetectVideoOptions {
  TORCH_ARG(DetectOptions, detect) = {};
  /// Stop after this many frames (0 = all).
  TORCH_ARG(int64_t, max_frames) = 0;
  /// A progress line (frames/s, ETA) while detecting.
  TORCH_ARG(bool, progress) = false;
};

/// detect() over a video file or image folder (io::FrameReader), one frame at a time so a long
/// video need not fit in memory; frame t of the result is the reader's t-th frame. IoError when
/// the input cannot be read or has no frames.
Detections detect_video(MoveNet net, const std::string& video, const DetectVideoOptions& options = {});

/// COCO-17 [..., 17, 3] (x, y, score) → the 19 keypoints [..., 19, 3] (x, y, confidence), scores
/// below `min_score` zeroed (see the file comment for neck and head top).
at::Tensor coco_to_keypoints(const at::Tensor& coco, double min_score = 0.2);

/// TF's crop_and_resize of one uint8 [H, W, 3] image through `region` (see CropRegion) to
/// [S, S, 3] float32: bilinear between pixel centres; a sample outside the image is 0.
at::Tensor crop_and_resize(const at::Tensor& image, const CropRegion& region, int64_t size);

}  // namespace smplcap::keypoints
