// SPDX-License-Identifier: BSD-3-Clause
// Faithfulness: MoveNet run by keypoints::Graph equals TF.js's own execution of the same files
// (tfjs-converter + tfjs-backend-cpu in node, tests/keypoints/tfjs_reference.mjs) to 1e-4 in every
// output value, on the project's synthetic renders (make_synthetic_data: several image sizes and
// poses; letterboxed, zoomed in, off-centre and partly cut off, small) and on frames with nobody.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "models_util.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/fs.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/image.h"
#include "smplcap/keypoints/movenet.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::keypoints;
namespace fs = std::filesystem;

namespace {

struct Case {
  std::string name;
  at::Tensor input;  // [S, S, 3] int32
};

// Synthetic renders of the licence-free body model, three frame sizes, two poses each.
const std::vector<std::pair<std::string, at::Tensor>>& renders() {
  static const auto frames = [] {
    std::vector<std::pair<std::string, at::Tensor>> out;
    body::SMPL model(body::make_synthetic_model());
    const std::vector<std::array<int, 2>> sizes{{320, 320}, {480, 360}, {240, 400}};
    for (size_t k = 0; k < sizes.size(); ++k) {
      const auto dir = smplcap::testing::temp_dir("movenet_renders_" + std::to_string(k));
      data::SyntheticDataOptions o;
      o.format("lsp");
      o.count(2);
      o.seed(11 + k);
      o.width(sizes[k][0]);
      o.height(sizes[k][1]);
      data::make_synthetic_data(model, dir, o);
      for (int i = 1; i <= o.count(); ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "im%04d.jpg", i);
        out.emplace_back(std::to_string(o.width()) + "x" + std::to_string(o.height()) + "/" + name,
                         io::read_image(dir + "/images/" + name));
      }
    }
    return out;
  }();
  return frames;
}

std::vector<Case> cases(int64_t s) {
  std::vector<Case> out;
  auto add = [&](const std::string& name, const at::Tensor& frame, const CropRegion& r) {
    out.push_back({name, crop_and_resize(frame, r, s).to(torch::kInt)});
  };
  for (const auto& [name, f] : renders()) {
    const double h = f.size(0), w = f.size(1), side = std::min(h, w);
    add(name + " letterbox", f, MoveNetImpl::letterbox(f.size(0), f.size(1)));
    const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
    // Zoomed in on the middle (body larger than the crop: limbs cut off).
    add(name + " zoom", f, CropRegion{cx - side / 4, cy - side / 4, cx + side / 4, cy + side / 4});
    // Off-centre: the body at the crop's left edge, partly outside it.
    add(name + " offset", f, CropRegion{cx, cy - side / 3, cx + 2 * side / 3, cy + side / 3});
    // Small: the frame in a crop twice its size (mostly zero padding).
    add(name + " small", f, CropRegion{cx - side, cy - side, cx + side, cy + side});
  }
  // Nobody: flat, black, noise, a gradient.
  torch::manual_seed(5);
  out.push_back({"nobody grey", torch::full({s, s, 3}, 128, torch::kInt)});
  out.push_back({"nobody black", torch::zeros({s, s, 3}, torch::kInt)});
  out.push_back({"nobody noise", torch::randint(0, 256, {s, s, 3}, torch::kInt)});
  out.push_back({"nobody gradient",
                 (torch::arange(s, torch::kInt) * 255).div(s - 1, "floor").view({1, s, 1}).expand({s, s, 3}).contiguous()});
  return out;
}

// Runs tfjs_reference.mjs on `inputs` [N, S, S, 3] int32 → [N, 1, 17, 3].
at::Tensor run_tfjs(const std::string& variant, const at::Tensor& inputs, std::string* log) {
  const auto dir = smplcap::testing::temp_dir("movenet_tfjs_" + variant);
  const std::string in = dir + "/in.bin", out = dir + "/out.bin", txt = dir + "/log.txt";
  {
    auto c = inputs.contiguous();
    std::ofstream f(in, std::ios::binary);
    f.write(static_cast<const char*>(c.data_ptr()), static_cast<std::streamsize>(c.numel() * 4));
  }
  const fs::path script = fs::path(__FILE__).parent_path() / "tfjs_reference.mjs";
  std::ostringstream cmd;
  cmd << smplcap::testing::node_binary() << " '" << script.string() << "' --tfjs '" << smplcap::testing::tfjs_dir()
      << "' --model '" << movenet_model_path(variant) << "' --input '" << in << "' --shape " << inputs.size(0) << ","
      << inputs.size(1) << "," << inputs.size(2) << ",3 --out '" << out << "' > '" << txt << "' 2>&1";
  const int rc = std::system(cmd.str().c_str());
  *log = read_file(txt);
  if (rc != 0) return {};
  const std::string bytes = read_file(out);
  if (static_cast<int64_t>(bytes.size()) != inputs.size(0) * 51 * 4) return {};
  return torch::from_blob(const_cast<char*>(bytes.data()), {inputs.size(0), 1, 17, 3}, torch::kFloat).clone();
}

// `stride` > 1 keeps every stride-th input (TF.js's CPU backend takes seconds per thunder image);
// 3, against 4 crops per render, still takes every kind of crop and two empty frames.
void expect_equal_to_tfjs(const std::string& variant, size_t stride) {
  MoveNet net(MoveNetOptions().variant(variant));
  std::vector<Case> cs;
  const auto all = cases(net->input_size());
  for (size_t k = 0; k < all.size(); k += stride) cs.push_back(all[k]);
  std::vector<at::Tensor> inputs;
  for (const auto& c : cs) inputs.push_back(c.input);
  auto x = torch::stack(inputs);
  std::string log;
  at::Tensor ref = run_tfjs(variant, x, &log);
  ASSERT_TRUE(ref.defined()) << "TF.js reference failed:\n" << log;
  at::Tensor ours = net->forward(x);
  ASSERT_EQ(ours.sizes(), ref.sizes());
  double worst = 0;
  for (size_t k = 0; k < cs.size(); ++k) {
    const double d = (ours[k] - ref[k]).abs().max().item<double>();
    const double top = ref[k][0].select(1, 2).max().item<double>();
    worst = std::max(worst, d);
    // One line per input for docs/keypoints.md: the largest difference and the best score.
    std::printf("  %-9s %-28s max |C++ - TF.js| = %.2e   best score %.3f\n", variant.c_str(), cs[k].name.c_str(), d, top);
    EXPECT_LE(d, 1e-4) << cs[k].name << "\nours " << ours[k] << "\nTF.js " << ref[k];
  }
  std::printf("  %s: %zu inputs, worst max |C++ - TF.js| = %.2e\n", variant.c_str(), cs.size(), worst);
  EXPECT_FALSE(ours.isnan().any().item<bool>());
}

}  // namespace

TEST(MoveNetTfjs, LightningEqualsTfjs) {
  SMPLCAP_REQUIRE_MOVENET("lightning", true);
  expect_equal_to_tfjs("lightning", 1);
}

TEST(MoveNetTfjs, ThunderEqualsTfjs) {
  SMPLCAP_REQUIRE_MOVENET("thunder", true);
  expect_equal_to_tfjs("thunder", 3);
}
