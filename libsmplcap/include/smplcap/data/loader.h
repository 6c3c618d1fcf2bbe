// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The mixed training loader (SPEC.md §5): each batch holds `batch_size` image samples drawn from
/// several datasets with per-dataset weights, plus `mocap_factor × batch_size` SMPL parameter
/// samples for the discriminators (64 + 3 × 64 by default). Worker threads prefetch whole batches;
/// batch b is a pure function of (seed, b), so the stream is identical for any number of workers.
///
/// Example:
/// \code
///   using namespace smplcap::data;
///   MixedLoader loader({read_lsp("/data/lsp"), read_coco("/data/coco")}, {0.3, 0.7},
///                      {read_mocap("/data/cmu.npz")}, LoaderOptions{});
///   Batch b = loader.next();   // b.images [64, 3, 224, 224], b.mocap_pose [192, 72]
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "smplcap/data/annotations.h"
#include "smplcap/data/preprocess.h"

namespace smplcap::data {

struct LoaderOptions {
  TORCH_ARG(int, batch_size) = 64;     ///< image samples per batch
  TORCH_ARG(int, mocap_factor) = 3;    ///< mocap samples per batch = mocap_factor × batch_size (0 = none)
  TORCH_ARG(int, num_workers) = 2;     ///< worker threads (0 = load on the calling thread)
  TORCH_ARG(int, prefetch) = 4;        ///< batches prepared ahead, at most
  TORCH_ARG(uint64_t, seed) = 0;
  /// Crop (camera::CropOptions, ImageNet-normalised by default) and augmentation (on).
  TORCH_ARG(SampleOptions, sample) = SampleOptions().augment(true);
  /// When an image cannot be read: false = throw (IoError naming image and sample), true = log it
  /// and draw another sample (deterministically).
  TORCH_ARG(bool, skip_bad) = false;
};

/// One training batch. Masks say which labels each sample has.
struct Batch {
  int64_t index = 0;        ///< batch number in the stream
  at::Tensor images;        ///< [B, 3, S, S] float32
  at::Tensor keypoints2d;   ///< [B, 19, 3] normalised crop coordinates + visibility
  at::Tensor keypoints3d;   ///< [B, 19, 4] metres + visibility
  at::Tensor pose;          ///< [B, 72]
  at::Tensor betas;         ///< [B, 10]
  at::Tensor height;        ///< [B]
  at::Tensor has_2d, has_3d, has_smpl, has_height;  ///< [B] bool
  at::Tensor dataset;       ///< [B] int64 index into the loader's datasets
  at::Tensor sample;        ///< [B] int64 sample index within that dataset
  at::Tensor transforms;    ///< [B, 2, 3] float64 original image px → crop px
  at::Tensor mocap_pose;    ///< [M, 72] (M = mocap_factor × B; empty when no mocap set)
  at::Tensor mocap_betas;   ///< [M, 10]
};

class MixedLoader {
 public:
  /// `weights` (one per dataset, ≥ 0, not all 0) are normalised; empty = proportional to size.
  /// Mocap sets are pooled and sampled uniformly.
  MixedLoader(std::vector<Annotations> datasets, std::vector<double> weights, std::vector<MocapSet> mocap,
              LoaderOptions options = {});
  ~MixedLoader();
  MixedLoader(const MixedLoader&) = delete;
  MixedLoader& operator=(const MixedLoader&) = delete;

  /// Batch b, computed on the calling thread (what the workers run).
  Batch batch(int64_t b) const;
  /// The next batch of the stream (from the prefetch queue when num_workers > 0).
  Batch next();
  /// Restarts the stream at batch `start` (e.g. when resuming a run).
  void reset(int64_t start = 0);

  const std::vector<Annotations>& datasets() const;
  const LoaderOptions& options() const;
  /// Normalised sampling weights.
  const std::vector<double>& weights() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace smplcap::data
