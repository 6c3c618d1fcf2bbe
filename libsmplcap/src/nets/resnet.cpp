// SPDX-License-Identifier: BSD-3-Clause
// torchvision's ResNet (He et al. 2016, "Deep Residual Learning"), v1.5 bottleneck, as the
// generator's encoder (SPEC.md §3; paper Section 2.1.2: "pre-trained ResNet50 ... pooled
// 2048-dimensional features").
#include "smplcap/nets/resnet.h"

#include <torch/torch.h>

#include "smplcap/core/error.h"

namespace smplcap::nets {
namespace {

namespace nn = torch::nn;

nn::Conv2d make_conv(int64_t in, int64_t out, int64_t k, int64_t stride, int64_t pad) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(false));
}

std::vector<int64_t> blocks_for_depth(int64_t depth) {
  switch (depth) {
    case 18: return {2, 2, 2, 2};
    case 34: return {3, 4, 6, 3};
    case 50: return {3, 4, 6, 3};
    default: break;
  }
  throw ConfigError(str("ResNet depth must be 18, 34 or 50, got ", depth));
}

void init_like_torchvision(nn::Module& m) {
  torch::NoGradGuard guard;
  for (auto& mod : m.modules(/*include_self=*/false)) {
    if (auto* conv = mod->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* bn = mod->as<nn::BatchNorm2d>()) {
      nn::init::ones_(bn->weight);
      nn::init::zeros_(bn->bias);
    }
  }
}

}  // namespace

ResNetBlockImpl::ResNetBlockImpl(int64_t inplanes_, int64_t planes_, int64_t stride_, bool bottleneck_)
    : inplanes(inplanes_), planes(planes_), stride(stride_), bottleneck(bottleneck_) {
  reset();
}

void ResNetBlockImpl::reset() {
  const int64_t expansion = bottleneck ? 4 : 1;
  if (bottleneck) {
    conv1 = register_module("conv1", make_conv(inplanes, planes, 1, 1, 0));
    bn1 = register_module("bn1", nn::BatchNorm2d(planes));
    conv2 = register_module("conv2", make_conv(planes, planes, 3, stride, 1));
    bn2 = register_module("bn2", nn::BatchNorm2d(planes));
    conv3 = register_module("conv3", make_conv(planes, planes * 4, 1, 1, 0));
    bn3 = register_module("bn3", nn::BatchNorm2d(planes * 4));
  } else {
    conv1 = register_module("conv1", make_conv(inplanes, planes, 3, stride, 1));
    bn1 = register_module("bn1", nn::BatchNorm2d(planes));
    conv2 = register_module("conv2", make_conv(planes, planes, 3, 1, 1));
    bn2 = register_module("bn2", nn::BatchNorm2d(planes));
  }
  if (stride != 1 || inplanes != planes * expansion) {
    downsample = register_module(
        "downsample", nn::Sequential(make_conv(inplanes, planes * expansion, 1, stride, 0),
                                     nn::BatchNorm2d(planes * expansion)));
  }
}

at::Tensor ResNetBlockImpl::forward(const at::Tensor& x) {
  auto out = torch::relu(bn1(conv1(x)));
  out = bn2(conv2(out));
  if (bottleneck) out = bn3(conv3(torch::relu(out)));
  auto identity = downsample ? downsample->forward(x) : x;
  return torch::relu(out + identity);
}

ResNetImpl::ResNetImpl(const ResNetOptions& options_) : options(options_) { reset(); }

void ResNetImpl::reset() {
  const auto counts = blocks_for_depth(options.depth());
  const bool bottleneck = options.depth() >= 50;
  SMPLCAP_CHECK(options.input_size() >= 32, ConfigError, "ResNet input_size must be >= 32, got ",
                options.input_size());
  conv1 = register_module("conv1", make_conv(3, 64, 7, 2, 3));
  bn1 = register_module("bn1", nn::BatchNorm2d(64));
  int64_t inplanes = 64;
  auto make_layer = [&](int64_t planes, int64_t blocks, int64_t stride) {
    nn::Sequential seq;
    for (int64_t i = 0; i < blocks; ++i) {
      seq->push_back(ResNetBlock(inplanes, planes, i == 0 ? stride : 1, bottleneck));
      inplanes = planes * (bottleneck ? 4 : 1);
    }
    return seq;
  };
  layer1 = register_module("layer1", make_layer(64, counts[0], 1));
  layer2 = register_module("layer2", make_layer(128, counts[1], 2));
  layer3 = register_module("layer3", make_layer(256, counts[2], 2));
  layer4 = register_module("layer4", make_layer(512, counts[3], 2));
  init_like_torchvision(*this);
}

int64_t ResNetImpl::feature_dim() const { return options.depth() >= 50 ? 2048 : 512; }

at::Tensor ResNetImpl::forward_features(const at::Tensor& images) {
  SMPLCAP_CHECK(images.dim() == 4 && images.size(1) == 3, ConfigError,
                "ResNet input must be [B, 3, H, W], got ", images.sizes());
  auto x = torch::relu(bn1(conv1(images)));
  x = torch::max_pool2d(x, 3, 2, 1);
  x = layer1->forward(x);
  x = layer2->forward(x);
  x = layer3->forward(x);
  return layer4->forward(x);
}

at::Tensor ResNetImpl::forward(const at::Tensor& images) {
  return forward_features(images).mean({2, 3});
}

double ResNetImpl::flops_per_image() const {
  // Counts 2·MACs of every convolution (BN, ReLU, pooling and additions are negligible).
  double flops = 0;
  int64_t hw = options.input_size();
  auto conv_out = [](int64_t h, int64_t k, int64_t s, int64_t p) { return (h + 2 * p - k) / s + 1; };
  auto add = [&](const nn::Conv2d& c, int64_t& h) {
    const auto& o = c->options;
    const int64_t k = o.kernel_size()->at(0), s = o.stride()->at(0);
    const int64_t p = k / 2;  // every ResNet convolution pads by k/2
    h = conv_out(h, k, s, p);
    flops += 2.0 * double(o.in_channels()) * double(o.out_channels()) * k * k * double(h) * double(h);
  };
  add(conv1, hw);
  hw = conv_out(hw, 3, 2, 1);  // max pool
  for (const auto& layer : {layer1, layer2, layer3, layer4}) {
    for (const auto& child : layer->children()) {
      auto block = std::dynamic_pointer_cast<ResNetBlockImpl>(child);
      int64_t h = hw, hd = hw;
      add(block->conv1, h);
      add(block->conv2, h);
      if (block->bottleneck) add(block->conv3, h);
      if (block->downsample)
        add(nn::Conv2d(std::dynamic_pointer_cast<nn::Conv2dImpl>(block->downsample->ptr(0))), hd);
      hw = h;
    }
  }
  return flops;
}

// --- batch-norm folding -------------------------------------------------------------------------

namespace {
FusedResNet::Conv fold(const nn::Conv2d& conv, const nn::BatchNorm2d& bn, bool channels_last) {
  torch::NoGradGuard guard;
  const auto& bo = bn->options;
  auto inv_std = torch::rsqrt(bn->running_var + bo.eps());
  auto gamma = bn->weight.defined() ? bn->weight : torch::ones_like(bn->running_var);
  auto beta = bn->bias.defined() ? bn->bias : torch::zeros_like(bn->running_var);
  auto scale = gamma * inv_std;
  FusedResNet::Conv out;
  out.weight = (conv->weight * scale.view({-1, 1, 1, 1})).detach().clone();
  out.bias = (beta - bn->running_mean * scale).detach().clone();
  if (conv->bias.defined()) out.bias = out.bias + conv->bias.detach() * scale;
  if (channels_last) out.weight = out.weight.contiguous(at::MemoryFormat::ChannelsLast);
  out.stride = conv->options.stride()->at(0);
  out.padding = conv->options.kernel_size()->at(0) / 2;  // k/2 throughout ResNet
  return out;
}
}  // namespace

FusedResNet ResNetImpl::fuse(bool channels_last) const {
  FusedResNet f;
  f.channels_last_ = channels_last;
  f.convs_.push_back(fold(conv1, bn1, channels_last));
  for (const auto& layer : {layer1, layer2, layer3, layer4}) {
    for (const auto& child : layer->children()) {
      auto b = std::dynamic_pointer_cast<ResNetBlockImpl>(child);
      FusedResNet::Block blk;
      blk.c1 = int(f.convs_.size());
      f.convs_.push_back(fold(b->conv1, b->bn1, channels_last));
      blk.c2 = int(f.convs_.size());
      f.convs_.push_back(fold(b->conv2, b->bn2, channels_last));
      if (b->bottleneck) {
        blk.c3 = int(f.convs_.size());
        f.convs_.push_back(fold(b->conv3, b->bn3, channels_last));
      }
      if (b->downsample) {
        blk.down = int(f.convs_.size());
        f.convs_.push_back(fold(nn::Conv2d(std::dynamic_pointer_cast<nn::Conv2dImpl>(b->downsample->ptr(0))),
                                nn::BatchNorm2d(std::dynamic_pointer_cast<nn::BatchNorm2dImpl>(b->downsample->ptr(1))),
                                channels_last));
      }
      f.blocks_.push_back(blk);
    }
  }
  return f;
}

at::Tensor FusedResNet::forward(const at::Tensor& images) const {
  SMPLCAP_CHECK(!convs_.empty(), ConfigError, "FusedResNet is empty: create it with ResNet::fuse()");
  SMPLCAP_CHECK(images.dim() == 4 && images.size(1) == 3, ConfigError,
                "ResNet input must be [B, 3, H, W], got ", images.sizes());
  c10::InferenceMode guard;
  auto conv = [&](const at::Tensor& x, int i) {
    const auto& c = convs_[size_t(i)];
    return at::conv2d(x, c.weight, c.bias, c.stride, c.padding);
  };
  auto x = channels_last_ ? images.contiguous(at::MemoryFormat::ChannelsLast) : images.contiguous();
  x = conv(x, 0).relu_();
  x = at::max_pool2d(x, 3, 2, 1);
  for (const auto& b : blocks_) {
    auto out = conv(x, b.c1).relu_();
    out = conv(out, b.c2);
    if (b.c3 >= 0) out = conv(out.relu_(), b.c3);
    out.add_(b.down >= 0 ? conv(x, b.down) : x);
    x = out.relu_();
  }
  return x.mean({2, 3});
}

}  // namespace smplcap::nets
