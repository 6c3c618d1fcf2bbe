// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Labels of a whole dataset in one common form (every reader in readers.h produces it), kept as
/// stacked tensors so that 300k-sample sets cost a few arrays rather than 300k small objects.
/// Coordinates are in original image pixels, as the file has them; joints are in the 19-keypoint
/// order of joints.h.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::data {

/// One sample's labels (views into an Annotations' tensors).
struct Annotation {
  std::string image_path;  ///< full path: image_root / relative path from the file
  at::Tensor keypoints2d;  ///< [19, 3] x, y (px), visibility 0/1
  at::Tensor keypoints3d;  ///< [19, 4] x, y, z (m), visibility 0/1; zeros when !has_3d
  at::Tensor pose;         ///< [72] SMPL axis-angle; zeros when !has_smpl
  at::Tensor betas;        ///< [10] SMPL shape; zeros when !has_smpl
  double height = 0;       ///< subject height (m); 0 when !has_height
  double center[2] = {0, 0};  ///< person centre (px) as the file gives it or the keypoint box's
  double scale = 0;        ///< person size / 200 px (the convention of every file format here)
  /// fx, fy, cx, cy (px) of the camera that took the image; all 0 when the dataset gives none.
  double intrinsics[4] = {0, 0, 0, 0};
  bool has_2d = false, has_3d = false, has_smpl = false, has_height = false;
};

/// All labels of one dataset. Tensors are float32 CPU; masks are bool [N].
struct Annotations {
  std::string dataset;   ///< "lsp", "lsp_ext", "mpii", "coco", "h36m", "mpi_inf_3dhp", "ipi", ...
  std::string source;    ///< the annotation file that was read (for error messages)
  std::string image_root;  ///< folder the relative image paths are relative to
  std::vector<std::string> image_paths;  ///< [N] relative paths exactly as the file names them
  at::Tensor keypoints2d;  ///< [N, 19, 3]
  at::Tensor keypoints3d;  ///< [N, 19, 4]
  at::Tensor pose;         ///< [N, 72]
  at::Tensor betas;        ///< [N, 10]
  at::Tensor height;       ///< [N]
  at::Tensor center;       ///< [N, 2]
  at::Tensor scale;        ///< [N]
  at::Tensor intrinsics;   ///< [N, 4] fx, fy, cx, cy (px); a row of zeros where the camera is unknown
  at::Tensor has_2d, has_3d, has_smpl, has_height;  ///< [N] bool
  int64_t skipped = 0;     ///< samples the reader dropped (bad labels, missing images) when asked to

  int64_t size() const { return static_cast<int64_t>(image_paths.size()); }
  /// Sample i (negative counts from the end); ConfigError when out of range.
  Annotation at(int64_t i) const;
  /// image_root joined with image_paths[i].
  std::string image_path(int64_t i) const;

  /// Empty (all-zero) labels for n samples: tensors allocated, masks false.
  static Annotations zeros(int64_t n);
  /// Keeps only the rows in `keep` ([M] int64 indices), in that order.
  Annotations select(const at::Tensor& keep) const;
  /// Checks shapes against each other; FormatError naming `source` otherwise.
  void validate() const;
};

/// Options shared by every reader.
struct ReaderOptions {
  /// Check that each referenced image exists. A missing one throws IoError naming the image, the
  /// annotation file and the sample index, or is skipped (and counted) with skip_bad.
  TORCH_ARG(bool, check_images) = false;
  /// Drop samples with corrupt labels (non-finite values, no labelled joint) or missing images
  /// instead of throwing; the count is in Annotations::skipped and is logged.
  TORCH_ARG(bool, skip_bad) = false;
  /// Folder the image paths are relative to; "" = the reader's default for that dataset layout.
  TORCH_ARG(std::string, image_root) = "";
};

/// A set of SMPL parameters for the discriminator (mocap: CMU / H36M MoSh, AMASS exports).
struct MocapSet {
  std::string source;
  at::Tensor pose;   ///< [N, 72] axis-angle, float32
  at::Tensor betas;  ///< [N, 10] float32 (zeros when the file has none)
  int64_t size() const { return pose.defined() ? pose.size(0) : 0; }
};

}  // namespace smplcap::data
