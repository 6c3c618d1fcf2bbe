// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The generator's encoder (SPEC.md §3): a torchvision-compatible ResNet-18/34/50 without its
/// classifier, global-average-pooled to [B, 512·expansion] (2048 for ResNet-50).
///
/// Submodules are registered under torchvision's exact names (`conv1`, `bn1`, `layer1.0.conv2`,
/// `layer1.0.downsample.0`, ...), so a torchvision state dict ports by name (see nets/weights.h);
/// the classifier `fc.*` entries of such a dict are ignored.
///
/// Example:
/// \code
///   smplcap::nets::ResNet net(smplcap::nets::ResNetOptions().depth(50));
///   net->eval();
///   auto z = net->forward(torch::randn({2, 3, 224, 224}));   // [2, 2048]
///   auto fast = net->fuse();                                 // BN folded, channels-last
///   auto z2 = fast.forward(torch::randn({2, 3, 224, 224}));  // same features, faster
/// \endcode
/// `ResNet` is a `ModuleHolder`, i.e. a shared pointer: copying it shares the weights.
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::nets {

/// Options of the ResNet encoder.
struct ResNetOptions {
  /// 18, 34 (basic blocks) or 50 (bottlenecks, the paper's choice).
  TORCH_ARG(int64_t, depth) = 50;
  /// Expected square input size in pixels (224 as in the paper); any size ≥ 32 works since the
  /// pooling is adaptive; it is used for shape checks and FLOP estimates.
  TORCH_ARG(int64_t, input_size) = 224;
};

/// One residual block: torchvision's `BasicBlock` (bottleneck = false) or `Bottleneck` (v1.5:
/// the stride sits on the 3×3 convolution). Children: conv1, bn1, conv2, bn2[, conv3, bn3]
/// [, downsample = Sequential(conv 1×1, bn)].
class ResNetBlockImpl : public torch::nn::Cloneable<ResNetBlockImpl> {
 public:
  ResNetBlockImpl(int64_t inplanes, int64_t planes, int64_t stride, bool bottleneck);
  void reset() override;
  /// x [B, inplanes, H, W] → [B, planes·expansion, H/stride, W/stride].
  at::Tensor forward(const at::Tensor& x);

  int64_t inplanes, planes, stride;
  bool bottleneck;
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  torch::nn::Sequential downsample{nullptr};
};
TORCH_MODULE(ResNetBlock);

class FusedResNet;

/// torchvision's ResNet up to the global average pool.
class ResNetImpl : public torch::nn::Cloneable<ResNetImpl> {
 public:
  explicit ResNetImpl(const ResNetOptions& options = {});
  /// (Re)creates all layers with torchvision's initialisation (Kaiming-normal fan-out convs,
  /// BN γ = 1, β = 0).
  void reset() override;
  /// images [B, 3, H, W] float, RGB, normalised with the ImageNet mean and std (exactly what a
  /// torchvision ResNet takes) → pooled features [B, feature_dim()].
  at::Tensor forward(const at::Tensor& images);
  /// Features before pooling: [B, feature_dim(), H/32, W/32].
  at::Tensor forward_features(const at::Tensor& images);
  /// 512 for depths 18/34, 2048 for 50.
  int64_t feature_dim() const;
  /// FLOPs (2 × multiply-accumulates) of one forward at `input_size`: ResNet-50 at 224 is 4.1 G
  /// multiply-accumulates (the figure usually quoted as "4.1 GFLOPs"), i.e. ≈ 8.2 GFLOP.
  double flops_per_image() const;

  /// An inference-only copy with every batch norm folded into the preceding convolution
  /// (W' = W·γ/√(σ²+ε), b' = β − μ·γ/√(σ²+ε)), using the current running statistics, in
  /// channels-last layout. Snapshot: later weight changes are not seen by the copy.
  FusedResNet fuse(bool channels_last = true) const;

  ResNetOptions options;
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
};
TORCH_MODULE(ResNet);

/// The batch-norm-folded, inference-only encoder produced by ResNetImpl::fuse(). Runs under
/// c10::InferenceMode; float32 CPU (or the device the weights were on).
class FusedResNet {
 public:
  FusedResNet() = default;
  /// images [B, 3, H, W] → [B, feature_dim]; no autograd.
  at::Tensor forward(const at::Tensor& images) const;
  bool empty() const { return convs_.empty(); }
  bool channels_last() const { return channels_last_; }

  /// One folded convolution (weight [O, I, k, k], bias [O]).
  struct Conv {
    at::Tensor weight, bias;
    int64_t stride = 1, padding = 0;
  };
  /// One block: indices into convs_ (c1, c2, c3 = -1 for basic blocks, down = -1 when none).
  struct Block {
    int c1 = -1, c2 = -1, c3 = -1, down = -1;
  };

 private:
  friend class ResNetImpl;
  std::vector<Conv> convs_;  // convs_[0] is the stem
  std::vector<Block> blocks_;
  bool channels_last_ = true;
};

}  // namespace smplcap::nets
