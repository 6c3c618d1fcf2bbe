// SPDX-License-Identifier: BSD-3-Clause
// The graph executor's ops against TensorFlow's definitions computed independently here: convolutions
// by a naive NHWC loop with TF's SAME/VALID padding, ResizeBilinear's three coordinate modes by hand,
// the index ops on small tensors; and the load-time errors.
#include "smplcap/keypoints/graph.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "smplcap/core/error.h"

using namespace smplcap;
using io::TfjsAttr;
using io::TfjsNode;

namespace {

TfjsAttr attr_s(const std::string& s) {
  TfjsAttr a;
  a.kind = TfjsAttr::Kind::String;
  a.s = s;
  return a;
}
TfjsAttr attr_i(int64_t i) {
  TfjsAttr a;
  a.kind = TfjsAttr::Kind::Int;
  a.i = i;
  return a;
}
TfjsAttr attr_b(bool b) {
  TfjsAttr a;
  a.kind = TfjsAttr::Kind::Bool;
  a.b = b;
  return a;
}
TfjsAttr attr_list(std::vector<int64_t> v) {
  TfjsAttr a;
  a.kind = TfjsAttr::Kind::List;
  a.list_i = std::move(v);
  return a;
}
TfjsAttr attr_strs(std::vector<std::string> v) {
  TfjsAttr a;
  a.kind = TfjsAttr::Kind::List;
  a.list_s = std::move(v);
  return a;
}
TfjsAttr attr_type(const std::string& t) {
  TfjsAttr a;
  a.kind = TfjsAttr::Kind::Type;
  a.type = t;
  return a;
}

// A graph builder: placeholders "x" (and more), constants, op nodes.
struct G {
  io::TfjsGraph g;
  G() { g.path = "test.json"; }
  G& placeholder(const std::string& name, const std::string& dtype = "DT_FLOAT") {
    g.nodes.push_back(TfjsNode{name, "Placeholder", {}, {{"dtype", attr_type(dtype)}}});
    return *this;
  }
  G& constant(const std::string& name, const at::Tensor& v) {
    g.nodes.push_back(TfjsNode{name, "Const", {}, {}});
    g.weights[name] = v;
    return *this;
  }
  G& op(const std::string& name, const std::string& op, std::vector<std::string> in,
        std::map<std::string, TfjsAttr> attr = {}) {
    g.nodes.push_back(TfjsNode{name, op, std::move(in), std::move(attr)});
    return *this;
  }
};

// TF's Conv2D / DepthwiseConv2dNative, written from the definition: out = ⌈in/stride⌉ (SAME) or
// ⌈(in − k + 1)/stride⌉ (VALID); pad_before = ⌊total/2⌋.
at::Tensor naive_conv(const at::Tensor& x, const at::Tensor& f, int64_t stride, const std::string& padding,
                      bool depthwise) {
  const int64_t n = x.size(0), h = x.size(1), w = x.size(2), c = x.size(3);
  const int64_t kh = f.size(0), kw = f.size(1), m = f.size(3);
  const int64_t oc = depthwise ? c * m : m;
  int64_t oh, ow, pt = 0, pl = 0;
  if (padding == "SAME") {
    oh = (h + stride - 1) / stride;
    ow = (w + stride - 1) / stride;
    pt = std::max<int64_t>((oh - 1) * stride + kh - h, 0) / 2;
    pl = std::max<int64_t>((ow - 1) * stride + kw - w, 0) / 2;
  } else {
    oh = (h - kh + stride) / stride;
    ow = (w - kw + stride) / stride;
  }
  auto y = torch::zeros({n, oh, ow, oc}, torch::kDouble);
  auto xd = x.to(torch::kDouble), fd = f.to(torch::kDouble);
  auto xa = xd.accessor<double, 4>();
  auto fa = fd.accessor<double, 4>();
  auto ya = y.accessor<double, 4>();
  for (int64_t b = 0; b < n; ++b)
    for (int64_t i = 0; i < oh; ++i)
      for (int64_t j = 0; j < ow; ++j)
        for (int64_t o = 0; o < oc; ++o) {
          double s = 0;
          for (int64_t di = 0; di < kh; ++di)
            for (int64_t dj = 0; dj < kw; ++dj) {
              const int64_t yi = i * stride + di - pt, xj = j * stride + dj - pl;
              if (yi < 0 || yi >= h || xj < 0 || xj >= w) continue;
              if (depthwise) {
                s += xa[b][yi][xj][o / m] * fa[di][dj][o / m][o % m];
              } else {
                for (int64_t ci = 0; ci < c; ++ci) s += xa[b][yi][xj][ci] * fa[di][dj][ci][o];
              }
            }
          ya[b][i][j][o] = s;
        }
  return y.to(torch::kFloat);
}

std::map<std::string, TfjsAttr> conv_attrs(int64_t stride, const std::string& padding) {
  return {{"strides", attr_list({1, stride, stride, 1})}, {"padding", attr_s(padding)},
          {"data_format", attr_s("NHWC")}, {"dilations", attr_list({1, 1, 1, 1})}};
}

}  // namespace

TEST(Graph, ConvolutionsMatchTfsDefinition) {
  torch::manual_seed(3);
  for (const std::string padding : {"SAME", "VALID"})
    for (int64_t stride : {1, 2})
      for (int64_t size : {7, 8}) {  // odd and even: SAME's extra pixel at the bottom/right
        SCOPED_TRACE(padding + " stride " + std::to_string(stride) + " size " + std::to_string(size));
        auto x = torch::randn({2, size, size + 1, 3});
        auto f = torch::randn({3, 3, 3, 4});
        auto fd = torch::randn({3, 3, 3, 2});
        auto bias = torch::randn({4});
        auto attrs = conv_attrs(stride, padding);
        auto fused = attrs;
        fused["fused_ops"] = attr_strs({"BiasAdd", "Relu6"});
        fused["num_args"] = attr_i(1);
        G b;
        b.placeholder("x").constant("f", f).constant("fd", fd).constant("bias", bias);
        b.op("conv", "Conv2D", {"x", "f"}, attrs);
        b.op("fused", "_FusedConv2D", {"x", "f", "bias"}, fused);
        b.op("dw", "DepthwiseConv2dNative", {"x", "fd"}, attrs);
        keypoints::Graph graph(b.g);
        auto out = graph.run({{"x", x}}, {"conv", "fused", "dw"});
        auto ref = naive_conv(x, f, stride, padding, false);
        EXPECT_LT((out[0] - ref).abs().max().item<float>(), 1e-4);
        EXPECT_LT((out[1] - (ref + bias).clamp(0, 6)).abs().max().item<float>(), 1e-4);
        EXPECT_LT((out[2] - naive_conv(x, fd, stride, padding, true)).abs().max().item<float>(), 1e-4);
      }
}

TEST(Graph, ResizeBilinearCoordinateModes) {
  auto x = torch::tensor({1.f, 2.f}).view({1, 1, 2, 1});
  auto run = [&](bool align, bool half) {
    G b;
    b.placeholder("x").constant("size", torch::tensor({1, 4}, torch::kInt32));
    b.op("r", "ResizeBilinear", {"x", "size"}, {{"align_corners", attr_b(align)}, {"half_pixel_centers", attr_b(half)}});
    return keypoints::Graph(b.g).run(x)[0].flatten();
  };
  // half_pixel_centers: src = (c + ½)/2 − ½ = −¼, ¼, ¾, 1¼ → clamped 1, 1.25, 1.75, 2.
  EXPECT_TRUE(torch::allclose(run(false, true), torch::tensor({1.f, 1.25f, 1.75f, 2.f})));
  // align_corners: src = c/3 → 1, 4/3, 5/3, 2.
  EXPECT_TRUE(torch::allclose(run(true, false), torch::tensor({1.f, 4.f / 3, 5.f / 3, 2.f})));
  // Neither (TF1 legacy): src = c/2 → 1, 1.5, 2, 2.
  EXPECT_TRUE(torch::allclose(run(false, false), torch::tensor({1.f, 1.5f, 2.f, 2.f})));
}

TEST(Graph, IndexAndShapeOps) {
  G b;
  b.placeholder("x", "DT_INT32");
  b.constant("two", torch::tensor(2, torch::kInt32)).constant("ax1", torch::tensor(1, torch::kInt32));
  b.constant("shape", torch::tensor({3, 2}, torch::kInt32));
  b.constant("idx", torch::tensor({{2, 1}, {0, 0}}, torch::kInt32));
  b.op("fd", "FloorDiv", {"x", "two"});
  b.op("am", "ArgMax", {"x", "ax1"}, {{"output_type", attr_type("DT_INT32")}});
  b.op("rs", "Reshape", {"x", "shape"});
  b.op("g", "GatherNd", {"rs", "idx"});
  b.op("u", "Unpack", {"x"}, {{"num", attr_i(2)}, {"axis", attr_i(0)}});
  b.op("p", "Pack", {"u:1", "u"}, {{"axis", attr_i(1)}});
  b.op("e", "ExpandDims", {"x", "ax1"});
  b.op("sq", "Squeeze", {"e"}, {{"squeeze_dims", attr_list({-2})}});
  b.op("c", "ConcatV2", {"x", "x", "ax1"});
  b.op("f", "Cast", {"fd"}, {{"DstT", attr_type("DT_FLOAT")}});
  keypoints::Graph graph(b.g);
  auto x = torch::tensor({{-7, 5, 5}, {3, -1, 8}}, torch::kInt32);
  auto o = graph.run({{"x", x}}, {"fd", "am", "g", "p", "sq", "c", "f"});
  EXPECT_TRUE(torch::equal(o[0], torch::tensor({{-4, 2, 2}, {1, -1, 4}}, torch::kInt32)));  // floor, not trunc
  EXPECT_TRUE(torch::equal(o[1], torch::tensor({1, 2}, torch::kInt32)));                    // first of a tie
  EXPECT_TRUE(torch::equal(o[2], torch::tensor({8, -7}, torch::kInt32)));
  EXPECT_TRUE(torch::equal(o[3], torch::stack({x[1], x[0]}, 1)));
  EXPECT_TRUE(torch::equal(o[4], x));
  EXPECT_TRUE(torch::equal(o[5], torch::cat({x, x}, 1)));
  EXPECT_EQ(o[6].scalar_type(), torch::kFloat);
}

TEST(Graph, FoldsConstantsWithoutChangingTheResult) {
  G b;
  b.placeholder("x").constant("a", torch::tensor({2.f})).constant("b", torch::tensor({3.f}));
  b.op("ab", "Mul", {"a", "b"}).op("s", "Sqrt", {"ab"}).op("y", "RealDiv", {"x", "s"});
  b.op("d", "SquaredDifference", {"y", "a"}).op("sig", "Sigmoid", {"d"});
  keypoints::Graph graph(b.g);
  EXPECT_EQ(graph.num_folded(), 2);
  EXPECT_EQ(graph.num_steps(), 3);
  EXPECT_EQ(graph.output_names(), std::vector<std::string>{"sig"});
  auto x = torch::tensor({1.f, -4.f});
  auto y = x / std::sqrt(6.f);
  EXPECT_TRUE(torch::allclose(graph.run(x)[0], torch::sigmoid((y - 2) * (y - 2))));
}

TEST(Graph, LoadTimeErrorsNameOpAndNode) {
  auto message = [](const io::TfjsGraph& g) -> std::string {
    try {
      keypoints::Graph graph(g);
    } catch (const FormatError& e) {
      return e.what();
    }
    return "";
  };
  G unknown;
  unknown.placeholder("x").op("weird", "MatrixInverse", {"x"});
  auto e = message(unknown.g);
  EXPECT_NE(e.find("'weird'"), std::string::npos) << e;
  EXPECT_NE(e.find("MatrixInverse"), std::string::npos) << e;
  EXPECT_NE(e.find("test.json"), std::string::npos) << e;
  G missing;
  missing.placeholder("x").op("m", "Mul", {"x", "nowhere"});
  EXPECT_NE(message(missing.g).find("nowhere"), std::string::npos);
  G bad_fused;
  auto attrs = conv_attrs(1, "SAME");
  attrs["fused_ops"] = attr_strs({"BiasAdd", "FusedBatchNorm"});
  attrs["num_args"] = attr_i(1);
  bad_fused.placeholder("x").constant("f", torch::zeros({1, 1, 1, 1})).constant("b", torch::zeros({1}));
  bad_fused.op("c", "_FusedConv2D", {"x", "f", "b"}, attrs);
  EXPECT_NE(message(bad_fused.g).find("FusedBatchNorm"), std::string::npos);
  G nchw;
  auto a2 = conv_attrs(1, "SAME");
  a2["data_format"] = attr_s("NCHW");
  nchw.placeholder("x").constant("f", torch::zeros({1, 1, 1, 1})).op("c", "Conv2D", {"x", "f"}, a2);
  EXPECT_NE(message(nchw.g).find("NCHW"), std::string::npos);
  G no_weight;
  no_weight.placeholder("x");
  no_weight.g.nodes.push_back(TfjsNode{"k", "Const", {}, {}});
  EXPECT_NE(message(no_weight.g).find("'k'"), std::string::npos);
  G cycle;
  cycle.op("a", "Identity", {"b"}).op("b", "Identity", {"a"});
  EXPECT_NE(message(cycle.g).find("cycle"), std::string::npos);
}

TEST(Graph, RunChecksFeeds) {
  G b;
  b.placeholder("x");
  b.g.nodes[0].attr["shape"] = TfjsAttr{};
  b.g.nodes[0].attr["shape"].kind = TfjsAttr::Kind::Shape;
  b.g.nodes[0].attr["shape"].shape = {1, -1};
  b.op("y", "Identity", {"x"});
  keypoints::Graph graph(b.g);
  EXPECT_NO_THROW(graph.run(torch::zeros({1, 5})));
  EXPECT_THROW(graph.run(torch::zeros({2, 5})), ConfigError);
  EXPECT_THROW(graph.run(std::map<std::string, at::Tensor>{}), ConfigError);
}
