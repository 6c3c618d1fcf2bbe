// SPDX-License-Identifier: BSD-3-Clause
// MoveNet from its TF.js graph files: the raw model, the tutorial's cropping for video, COCO-17 → 19
// (keypoints/movenet.h).
#include "smplcap/keypoints/movenet.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/allocator.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/core/progress.h"
#include "smplcap/io/frames.h"
#include "smplcap/io/tfjs_graph.h"
#include "smplcap/keypoints/graph.h"

namespace smplcap::keypoints {

namespace {

const char* kFetchHint =
    "fetch it with `./dev.sh deps` or `tools/fetch_models.sh` (thunder: `tools/fetch_models.sh --thunder`), "
    "or point SMPLCAP_MODELS at a folder that holds it";

int64_t keypoint_index(const std::string& name) {
  const auto& names = body::keypoint_names();
  auto it = std::find(names.begin(), names.end(), name);
  SMPLCAP_CHECK(it != names.end(), ConfigError, "body::keypoint_names() has no '", name, "'");
  return it - names.begin();
}

// Frames as the detector takes them: uint8 [H, W, 3] contiguous.
at::Tensor to_rgb(const at::Tensor& frame, size_t k) {
  SMPLCAP_CHECK(frame.defined(), ConfigError, "MoveNet::detect: frame ", k, " is empty");
  SMPLCAP_CHECK(frame.scalar_type() == at::kByte, ConfigError, "MoveNet::detect: frame ", k,
                " must be uint8 RGB, got ", frame.scalar_type());
  at::Tensor f = frame.cpu();
  if (f.dim() == 2) f = f.unsqueeze(-1);
  SMPLCAP_CHECK(f.dim() == 3, ConfigError, "MoveNet::detect: frame ", k, " must be [H, W, 3] (or [H, W], [H, W, 1], [H, W, 4]), got ",
                frame.sizes());
  SMPLCAP_CHECK(f.size(0) > 0 && f.size(1) > 0, ConfigError, "MoveNet::detect: frame ", k, " has no pixels (", frame.sizes(), ")");
  if (f.size(2) == 1) f = f.expand({f.size(0), f.size(1), 3});  // gray → RGB
  else if (f.size(2) == 4) f = f.narrow(2, 0, 3);                // RGBA → RGB (alpha ignored)
  SMPLCAP_CHECK(f.size(2) == 3, ConfigError, "MoveNet::detect: frame ", k, " has ", f.size(2),
                " channels (1, 3 or 4 are accepted)");
  return f.contiguous();
}

// For each of `size` crop samples along an axis: source coordinate, whether it is inside, the two
// neighbours and the weight of the second (TF's crop_and_resize kernel).
struct AxisSamples {
  at::Tensor lo, hi, lerp, valid;
};
AxisSamples axis_samples(double c0, double c1, int64_t n, int64_t size) {
  std::vector<int64_t> lo(size), hi(size);
  std::vector<float> lerp(size), valid(size);
  const double step = size > 1 ? (c1 - c0) / (size - 1) : 0;
  for (int64_t r = 0; r < size; ++r) {
    const double in = size > 1 ? c0 + r * step : 0.5 * (c0 + c1);
    const bool ok = in >= 0 && in <= n - 1;
    const double f = ok ? std::floor(in) : 0;
    lo[r] = ok ? static_cast<int64_t>(f) : 0;
    hi[r] = ok ? static_cast<int64_t>(std::ceil(in)) : 0;
    lerp[r] = ok ? static_cast<float>(in - f) : 0.f;
    valid[r] = ok ? 1.f : 0.f;
  }
  return {torch::tensor(lo, torch::kLong), torch::tensor(hi, torch::kLong), torch::tensor(lerp), torch::tensor(valid)};
}

}  // namespace

std::string default_models_dir() {
  if (const char* env = std::getenv("SMPLCAP_MODELS"); env && *env) return env;
  const char* home = std::getenv("HOME");
  return std::string(home && *home ? home : ".") + "/.cache/smplcap/models";
}

std::string movenet_model_path(const std::string& variant, const std::string& dir) {
  SMPLCAP_CHECK(variant == "lightning" || variant == "thunder", ConfigError, "MoveNet variant '", variant,
                "' (expected \"lightning\" or \"thunder\")");
  return (std::filesystem::path(dir.empty() ? default_models_dir() : dir) / ("movenet-" + variant + ".json")).string();
}

at::Tensor crop_and_resize(const at::Tensor& image, const CropRegion& region, int64_t size) {
  SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3, ConfigError, "crop_and_resize: image must be [H, W, 3], got ",
                image.sizes());
  SMPLCAP_CHECK(size > 0, ConfigError, "crop_and_resize: size must be positive");
  const int64_t h = image.size(0), w = image.size(1);
  auto ys = axis_samples(region.y0, region.y1, h, size);
  auto xs = axis_samples(region.x0, region.x1, w, size);
  auto img = image.to(at::kFloat);
  auto top = img.index_select(0, ys.lo), bot = img.index_select(0, ys.hi);
  auto tl = top.index_select(1, xs.lo), tr = top.index_select(1, xs.hi);
  auto bl = bot.index_select(1, xs.lo), br = bot.index_select(1, xs.hi);
  auto xl = xs.lerp.view({1, size, 1});
  auto t = tl + (tr - tl) * xl;
  auto b = bl + (br - bl) * xl;
  auto out = t + (b - t) * ys.lerp.view({size, 1, 1});
  return out * (ys.valid.view({size, 1, 1}) * xs.valid.view({1, size, 1}));
}

at::Tensor coco_to_keypoints(const at::Tensor& coco, double min_score) {
  SMPLCAP_CHECK(coco.dim() >= 2 && coco.size(-2) == kNumCoco && coco.size(-1) == 3, ConfigError,
                "coco_to_keypoints: expected [..., 17, 3], got ", coco.sizes());
  static const int64_t neck = keypoint_index("neck");
  auto c = coco.to(at::kFloat);
  auto keep = (c.select(-1, 2) >= min_score).unsqueeze(-1);
  c = c * keep;  // below threshold: (0, 0, 0), the "missing" marker every reader uses
  auto out = body::map_joints(c, body::joint_map("coco"));
  auto ls = c.select(-2, kLeftShoulder), rs = c.select(-2, kRightShoulder);
  auto both = (ls.select(-1, 2) > 0) & (rs.select(-1, 2) > 0);
  auto xy = (ls.narrow(-1, 0, 2) + rs.narrow(-1, 0, 2)) * 0.5;
  auto conf = at::minimum(ls.select(-1, 2), rs.select(-1, 2)).unsqueeze(-1);
  auto n = at::cat({xy, conf}, -1) * both.unsqueeze(-1);
  out.select(-2, neck).copy_(n);
  return out;
}

MoveNetImpl::MoveNetImpl(const MoveNetOptions& options_) : options(options_) {
  // Every forward allocates the same multi-MB activations: the caching allocator saves their
  // first-touch page faults (the library's default, core/allocator.h).
  enable_caching_allocator_by_default();
  reset();
}

void MoveNetImpl::reset() {
  const std::string path = movenet_model_path(options.variant(), options.models_dir());
  SMPLCAP_CHECK(std::filesystem::exists(path), IoError, "MoveNet ", options.variant(), ": ", path,
                " does not exist; ", kFetchHint);
  io::TfjsGraph g;
  try {
    g = io::read_tfjs_graph(path);
  } catch (const IoError& e) {
    throw IoError(str(e.what(), "; ", kFetchHint));
  }
  // Damaged weights (NaN or Inf) would run and give non-finite keypoints far downstream: name the
  // model file and the weight here.
  for (const auto& [name, w] : g.weights) {
    if (!w.is_floating_point() || w.numel() == 0) continue;
    const int64_t bad = torch::isfinite(w).logical_not().sum().item<int64_t>();
    SMPLCAP_CHECK(bad == 0, FormatError, path, ": weight '", name, "' ", w.sizes(), " holds ", bad,
                  " non-finite value", bad == 1 ? "" : "s", "; the model file is damaged (", kFetchHint, ")");
  }
  auto graph = std::make_shared<const Graph>(g);
  SMPLCAP_CHECK(graph->input_names().size() == 1 && graph->input_shapes()[0].size() == 4 &&
                    graph->input_shapes()[0][1] > 0 && graph->input_shapes()[0][1] == graph->input_shapes()[0][2],
                FormatError, path, ": expected one [1, S, S, 3] input, as MoveNet has");
  input_size_ = graph->input_shapes()[0][1];
  graph_ = std::move(graph);
}

void MoveNetImpl::pretty_print(std::ostream& stream) const {
  stream << "smplcap::keypoints::MoveNet(variant=" << options.variant() << ", input_size=" << input_size_ << ")";
}

at::Tensor MoveNetImpl::forward(const at::Tensor& images) {
  const int64_t s = input_size_;
  SMPLCAP_CHECK(images.dim() == 4 && images.size(1) == s && images.size(2) == s && images.size(3) == 3, ConfigError,
                "MoveNet ", options.variant(), " takes [B, ", s, ", ", s, ", 3] RGB, got ", images.sizes());
  SMPLCAP_CHECK(!at::isFloatingType(images.scalar_type()) && images.scalar_type() != at::kBool, ConfigError,
                "MoveNet takes integer RGB in 0-255 (uint8 or int), got ", images.scalar_type());
  std::vector<at::Tensor> out;
  for (int64_t b = 0; b < images.size(0); ++b) out.push_back(graph_->run(images.slice(0, b, b + 1))[0]);
  if (out.empty()) return torch::zeros({0, 1, kNumCoco, 3});
  return at::cat(out, 0);
}

at::Tensor MoveNetImpl::detect_in_region(const at::Tensor& frame, const CropRegion& region) {
  const int64_t s = input_size_;
  // The tutorial casts the float crop to int32 (truncation) before the model.
  auto crop = crop_and_resize(frame, region, s).to(at::kInt).unsqueeze(0);
  auto raw = forward(crop)[0][0];  // [17, 3] (y, x, score) in [0, 1] of the crop's outer edges
  // [0, 1] over the crop's outer edges → crop pixel centres → image pixels.
  auto u = raw.select(1, 1).to(at::kDouble) * s - 0.5;
  auto v = raw.select(1, 0).to(at::kDouble) * s - 0.5;
  const double sx = s > 1 ? (region.x1 - region.x0) / (s - 1) : 0, sy = s > 1 ? (region.y1 - region.y0) / (s - 1) : 0;
  auto x = region.x0 + u * sx, y = region.y0 + v * sy;
  return at::stack({x, y, raw.select(1, 2).to(at::kDouble)}, 1).to(at::kFloat);
}

CropRegion MoveNetImpl::letterbox(int64_t height, int64_t width) {
  // A square of side max(H, W) centred on the image (the tutorial's init_crop_region).
  const double half = 0.5 * (std::max(height, width) - 1);
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1);
  return CropRegion{cx - half, cy - half, cx + half, cy + half};
}

CropRegion MoveNetImpl::next_region(const at::Tensor& coco, int64_t height, int64_t width, double thr) {
  SMPLCAP_CHECK(coco.dim() == 2 && coco.size(0) == kNumCoco && coco.size(1) == 3, ConfigError,
                "MoveNet::next_region: expected [17, 3], got ", coco.sizes());
  auto k = coco.to(at::kDouble).contiguous();
  auto a = k.accessor<double, 2>();
  auto score = [&](int j) { return a[j][2]; };
  const bool torso = (score(kLeftHip) > thr || score(kRightHip) > thr) &&
                     (score(kLeftShoulder) > thr || score(kRightShoulder) > thr);
  if (!torso) return letterbox(height, width);
  const double cx = 0.5 * (a[kLeftHip][0] + a[kRightHip][0]), cy = 0.5 * (a[kLeftHip][1] + a[kRightHip][1]);
  double torso_x = 0, torso_y = 0, body_x = 0, body_y = 0;
  for (int j : {kLeftShoulder, kRightShoulder, kLeftHip, kRightHip}) {
    torso_x = std::max(torso_x, std::abs(cx - a[j][0]));
    torso_y = std::max(torso_y, std::abs(cy - a[j][1]));
  }
  for (int j = 0; j < kNumCoco; ++j) {
    if (score(j) < thr) continue;
    body_x = std::max(body_x, std::abs(cx - a[j][0]));
    body_y = std::max(body_y, std::abs(cy - a[j][1]));
  }
  double half = std::max({1.9 * torso_x, 1.9 * torso_y, 1.2 * body_x, 1.2 * body_y});
  half = std::min(half, std::max({cx, width - cx, cy, height - cy}));
  if (!(half > 0) || half > 0.5 * std::max(height, width)) return letterbox(height, width);
  return CropRegion{cx - half, cy - half, cx + half, cy + half};
}

namespace {

constexpr int kMinSearchKeypoints = 5;  // keypoints above crop_keypoint_score a search candidate needs
constexpr double kMinTargetIou = 0.1;   // overlap with the target a candidate needs to count as that person

bool has_torso(const at::Tensor& coco, double thr) {
  auto a = coco.accessor<float, 2>();
  return (a[kLeftHip][2] > thr || a[kRightHip][2] > thr) && (a[kLeftShoulder][2] > thr || a[kRightShoulder][2] > thr);
}

double box_iou(const camera::Box& a, const camera::Box& b) {
  const double ix = std::max(0.0, std::min(a.x1, b.x1) - std::max(a.x0, b.x0));
  const double iy = std::max(0.0, std::min(a.y1, b.y1) - std::max(a.y0, b.y0));
  const double inter = ix * iy, uni = (a.x1 - a.x0) * (a.y1 - a.y0) + (b.x1 - b.x0) * (b.y1 - b.y0) - inter;
  return uni > 0 ? inter / uni : 0.0;
}

bool same_region(const CropRegion& a, const CropRegion& b) {
  return a.x0 == b.x0 && a.y0 == b.y0 && a.x1 == b.x1 && a.y1 == b.y1;
}

/// The search windows: the letterbox, then 2 × 2 squares of 2/3 and 3 × 3 of 1/2 the longer side,
/// spread evenly over the frame (one position along a side shorter than the square), no duplicates.
std::vector<CropRegion> search_windows(int64_t height, int64_t width) {
  std::vector<CropRegion> w{MoveNetImpl::letterbox(height, width)};
  const double longer = double(std::max(height, width));
  auto centres = [](double size, double side, int k) {
    std::vector<double> c;
    if (side >= size || k == 1) return std::vector<double>{0.5 * (size - 1)};
    const double lo = 0.5 * (side - 1), hi = size - 1 - lo;
    for (int i = 0; i < k; ++i) c.push_back(lo + (hi - lo) * i / (k - 1));
    return c;
  };
  for (auto [frac, k] : {std::pair<double, int>{2.0 / 3.0, 2}, {0.5, 3}}) {
    const double side = std::round(frac * longer), half = 0.5 * (side - 1);
    for (double cy : centres(double(height), side, k))
      for (double cx : centres(double(width), side, k)) {
        CropRegion r{cx - half, cy - half, cx + half, cy + half};
        if (std::none_of(w.begin(), w.end(), [&](const CropRegion& q) { return same_region(q, r); })) w.push_back(r);
      }
  }
  return w;
}

}  // namespace

FrameDetection MoveNetImpl::detect_frame(const at::Tensor& frame, const FrameDetection& previous,
                                         const DetectOptions& options_) {
  return detect_frame_impl(to_rgb(frame, 0), previous, options_);
}

FrameDetection MoveNetImpl::detect_frame_impl(const at::Tensor& rgb, const FrameDetection& previous,
                                              const DetectOptions& options_) {
  FrameDetection d;
  d.height = rgb.size(0);
  d.width = rgb.size(1);
  const double thr = options_.crop_keypoint_score();
  const bool follow =
      options_.track() && previous.coco.defined() && previous.height == d.height && previous.width == d.width;
  const CropRegion box = letterbox(d.height, d.width);
  d.crop = follow ? next_region(previous.coco, d.height, d.width, thr) : box;
  if (follow) {
    d.target = previous.target;
    d.target_seen = previous.target_seen;
  } else {
    d.target = camera::person_box(options_.person());
    if (d.target) {
      const auto& b = *d.target;
      SMPLCAP_CHECK(!(b.x1 <= 1.5 && b.y1 <= 1.5 && d.width > 16 && d.height > 16), ConfigError,
                    "person: the box (x, y, w, h) = (", b.x0, ", ", b.y0, ", ", b.x1 - b.x0, ", ", b.y1 - b.y0,
                    ") looks like fractions of the frame: it is image pixels (multiply by the frame size, ", d.width,
                    " x ", d.height, ")");
      SMPLCAP_CHECK(b.x1 > 0 && b.y1 > 0 && b.x0 < double(d.width) && b.y0 < double(d.height), ConfigError,
                    "person: the box (x, y, w, h) = (", b.x0, ", ", b.y0, ", ", b.x1 - b.x0, ", ", b.y1 - b.y0,
                    ") lies outside the ", d.width, " x ", d.height, " frame (it is image pixels: top-left corner and size)");
    }
  }
  if (!options_.search() || !same_region(d.crop, box)) {
    // Following the person of the previous frame (or the tutorial's letterbox without a search).
    d.coco = detect_in_region(rgb, d.crop);
    if (auto b = camera::keypoint_box(d.coco, thr); b && has_torso(d.coco, thr)) d.target = b, d.target_seen = true;
    d.keypoints = coco_to_keypoints(d.coco, options_.min_score());
    return d;
  }
  // Nobody followed: search the frame and choose (movenet.h, "Which person").
  struct Candidate {
    CropRegion window;
    at::Tensor coco;
    camera::Box box;
  };
  std::vector<Candidate> found;
  at::Tensor letterbox_coco;
  for (const auto& w : search_windows(d.height, d.width)) {
    auto coco = detect_in_region(rgb, w);
    if (!letterbox_coco.defined()) letterbox_coco = coco;
    const int64_t n = (coco.select(1, 2) > thr).sum().item<int64_t>();
    auto b = camera::keypoint_box(coco, thr);
    if (b && n >= kMinSearchKeypoints && has_torso(coco, thr)) found.push_back({w, coco, *b});
  }
  const Candidate* pick = nullptr;
  double best = 0;
  if (d.target) {  // the caller's box, or the followed person's last box
    best = kMinTargetIou;
    for (const auto& c : found)
      if (double v = box_iou(c.box, *d.target); v >= best) best = v, pick = &c;
  }
  if (!pick && options_.person().empty()) {  // the largest person (after a loss: anyone, largest first)
    best = 0;
    for (const auto& c : found)
      if (double v = std::hypot(c.box.x1 - c.box.x0, c.box.y1 - c.box.y0); v > best) best = v, pick = &c;
  }
  if (!pick) {
    // Nobody (or nobody where the caller's person is): the letterbox's detection, and with a chosen
    // person no one else's keypoints.
    d.crop = box;
    d.coco = letterbox_coco.clone();
    if (!options_.person().empty()) d.coco.select(1, 2).zero_();
  } else {
    // The chosen person, detected again in their own crop (as the next frame will be).
    d.crop = next_region(pick->coco, d.height, d.width, thr);
    d.coco = same_region(d.crop, pick->window) ? pick->coco : detect_in_region(rgb, d.crop);
    if (!has_torso(d.coco, thr)) d.crop = pick->window, d.coco = pick->coco;
    d.target = camera::keypoint_box(d.coco, thr).value_or(pick->box);
    d.target_seen = true;
  }
  d.keypoints = coco_to_keypoints(d.coco, options_.min_score());
  return d;
}

Detections MoveNetImpl::detect(const std::vector<at::Tensor>& frames, const DetectOptions& options_) {
  const int64_t n = static_cast<int64_t>(frames.size());
  auto keypoints = torch::zeros({n, body::kNumKeypoints, 3});
  auto coco = torch::zeros({n, kNumCoco, 3});
  auto crops = torch::zeros({n, 4}, torch::kDouble);
  FrameDetection prev;
  for (int64_t t = 0; t < n; ++t) {
    prev = detect_frame_impl(to_rgb(frames[t], t), prev, options_);
    keypoints[t].copy_(prev.keypoints);
    coco[t].copy_(prev.coco);
    crops[t] = torch::tensor({prev.crop.x0, prev.crop.y0, prev.crop.x1, prev.crop.y1}, torch::kDouble);
  }
  return {keypoints, coco, crops};
}

Detections MoveNetImpl::detect(const at::Tensor& frames, const DetectOptions& options_) {
  SMPLCAP_CHECK(frames.defined() && (frames.dim() == 3 || frames.dim() == 4), ConfigError,
                "MoveNet::detect: frames must be [N, H, W, C] or [H, W, C]");
  if (frames.dim() == 3) return detect(std::vector<at::Tensor>{frames}, options_);
  auto parts = frames.unbind(0);
  return detect(std::vector<at::Tensor>(parts.begin(), parts.end()), options_);
}

Detections detect_video(MoveNet net, const std::string& video, const DetectVideoOptions& options) {
  io::FrameReader reader(video);
  const int64_t limit = options.max_frames();
  const int64_t total = limit > 0 && (reader.count() == 0 || limit < reader.count()) ? limit : reader.count();
  std::unique_ptr<Progress> progress;
  if (options.progress()) progress = std::make_unique<Progress>("detecting 2D keypoints", total, "frame");
  std::vector<at::Tensor> keypoints, coco, crops;
  FrameDetection prev;
  at::Tensor frame;
  using clock = std::chrono::steady_clock;
  double decode_s = 0, detect_s = 0;
  auto since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  for (;;) {
    auto t0 = clock::now();
    if (!((limit <= 0 || int64_t(keypoints.size()) < limit) && reader.next(frame))) break;
    decode_s += since(t0);
    t0 = clock::now();
    prev = net->detect_frame(frame, prev, options.detect());  // io's frames are RGB, as the detector takes
    detect_s += since(t0);
    keypoints.push_back(prev.keypoints);
    coco.push_back(prev.coco);
    crops.push_back(torch::tensor({prev.crop.x0, prev.crop.y0, prev.crop.x1, prev.crop.y1}, torch::kDouble));
    if (progress) progress->advance();
  }
  if (progress) progress->finish();
  SMPLCAP_CHECK(!keypoints.empty(), IoError, video, ": no frames to detect keypoints in");
  Detections d{torch::stack(keypoints), torch::stack(coco), torch::stack(crops), decode_s, detect_s};
  const int64_t nobody = (d.keypoints.select(2, 2) > 0).sum(1).eq(0).sum().item<int64_t>();
  if (nobody > 0)
    log_warning(video, ": no person detected in ", nobody, " of ", d.keypoints.size(0),
                " frames (every keypoint scored below ", options.detect().min_score(), "); their keypoints are 0");
  return d;
}

}  // namespace smplcap::keypoints
