// SPDX-License-Identifier: BSD-3-Clause
// The TF.js graph executor (keypoints/graph.h): node → step compilation, constant folding, run.
#include "smplcap/keypoints/graph.h"

#include <torch/types.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <set>

#include "smplcap/core/error.h"

namespace smplcap::keypoints {

namespace {

using Tensors = std::vector<at::Tensor>;
using Fn = std::function<Tensors(const Tensors&)>;
using io::TfjsAttr;
using io::TfjsNode;

// Everything an op builder needs: the node, where it came from (for messages) and the values of
// its inputs that are already known at load (nullptr where not constant).
struct NodeCtx {
  const TfjsNode& node;
  const std::string& path;
  std::vector<const at::Tensor*> const_in;

  std::string what() const { return str(path, ": node '", node.name, "' (", node.op, ")"); }
  const TfjsAttr& attr(const std::string& key) const {
    const TfjsAttr* a = node.find(key);
    SMPLCAP_CHECK(a, FormatError, what(), " has no attribute '", key, "'");
    return *a;
  }
  int64_t attr_int(const std::string& key, std::optional<int64_t> def = std::nullopt) const {
    const TfjsAttr* a = node.find(key);
    if (!a && def) return *def;
    SMPLCAP_CHECK(a && a->kind == TfjsAttr::Kind::Int, FormatError, what(), ": attribute '", key,
                  "' is missing or not an integer");
    return a->i;
  }
  bool attr_bool(const std::string& key, bool def) const {
    const TfjsAttr* a = node.find(key);
    if (!a) return def;
    SMPLCAP_CHECK(a->kind == TfjsAttr::Kind::Bool, FormatError, what(), ": attribute '", key, "' is not a bool");
    return a->b;
  }
  std::string attr_str(const std::string& key, const std::string& def) const {
    const TfjsAttr* a = node.find(key);
    if (!a) return def;
    SMPLCAP_CHECK(a->kind == TfjsAttr::Kind::String, FormatError, what(), ": attribute '", key, "' is not a string");
    return a->s;
  }
  std::vector<int64_t> attr_ints(const std::string& key, std::vector<int64_t> def) const {
    const TfjsAttr* a = node.find(key);
    if (!a) return def;
    SMPLCAP_CHECK(a->kind == TfjsAttr::Kind::List, FormatError, what(), ": attribute '", key, "' is not a list");
    return a->list_i;
  }
  void need_inputs(size_t lo, size_t hi = SIZE_MAX) const {
    const size_t n = node.inputs.size();
    SMPLCAP_CHECK(n >= lo && n <= hi, FormatError, what(), " has ", n, " inputs, expected ",
                  hi == lo ? str(lo) : hi == SIZE_MAX ? str("at least ", lo) : str(lo, " to ", hi));
  }
};

at::ScalarType tf_dtype(const std::string& t, const std::string& what) {
  if (t == "DT_FLOAT") return at::kFloat;
  if (t == "DT_INT32") return at::kInt;
  if (t == "DT_INT64") return at::kLong;
  if (t == "DT_BOOL") return at::kBool;
  if (t == "DT_DOUBLE") return at::kDouble;
  if (t == "DT_UINT8") return at::kByte;
  throw FormatError(str(what, ": dtype '", t, "' is not supported (DT_FLOAT, DT_INT32, DT_INT64, DT_BOOL, DT_DOUBLE, DT_UINT8)"));
}

std::vector<int64_t> int_values(const at::Tensor& t) {
  auto l = t.to(at::kLong).contiguous().flatten();
  return {l.data_ptr<int64_t>(), l.data_ptr<int64_t>() + l.numel()};
}
int64_t scalar_int(const at::Tensor& t, const std::string& what) {
  SMPLCAP_CHECK(t.numel() == 1, ConfigError, what, ": expected a scalar, got a tensor of shape ", t.sizes());
  return int_values(t)[0];
}
int64_t wrap_axis(int64_t axis, int64_t rank, const std::string& what) {
  int64_t a = axis < 0 ? axis + rank : axis;
  SMPLCAP_CHECK(a >= 0 && a < rank, ConfigError, what, ": axis ", axis, " out of range for rank ", rank);
  return a;
}

// ---- convolutions -----------------------------------------------------------------------------

struct ConvSpec {
  int64_t sh = 1, sw = 1, dh = 1, dw = 1;
  std::string padding;                 // SAME, VALID, EXPLICIT
  std::vector<int64_t> explicit_pads;  // NHWC pairs (8 values)
};

ConvSpec conv_spec(const NodeCtx& c) {
  SMPLCAP_CHECK(c.attr_str("data_format", "NHWC") == "NHWC", FormatError, c.what(), ": data_format '",
                c.attr_str("data_format", "NHWC"), "' is not supported (NHWC only)");
  ConvSpec s;
  auto st = c.attr_ints("strides", {1, 1, 1, 1});
  auto di = c.attr_ints("dilations", {1, 1, 1, 1});
  SMPLCAP_CHECK(st.size() == 4 && di.size() == 4 && st[0] == 1 && st[3] == 1 && di[0] == 1 && di[3] == 1,
                FormatError, c.what(), ": strides/dilations must be [1, h, w, 1]");
  s.sh = st[1];
  s.sw = st[2];
  s.dh = di[1];
  s.dw = di[2];
  SMPLCAP_CHECK(s.sh > 0 && s.sw > 0 && s.dh > 0 && s.dw > 0, FormatError, c.what(), ": non-positive stride or dilation");
  s.padding = c.attr_str("padding", "");
  SMPLCAP_CHECK(s.padding == "SAME" || s.padding == "VALID" || s.padding == "EXPLICIT", FormatError, c.what(),
                ": padding '", s.padding, "' (expected SAME, VALID or EXPLICIT)");
  if (s.padding == "EXPLICIT") {
    s.explicit_pads = c.attr_ints("explicit_paddings", {});
    SMPLCAP_CHECK(s.explicit_pads.size() == 8, FormatError, c.what(), ": explicit_paddings needs 8 values");
  }
  return s;
}

// TF's padding for one spatial axis: {before, after}.
std::array<int64_t, 2> tf_pads(const ConvSpec& s, int64_t in, int64_t k, int64_t stride, int64_t dil, int axis) {
  if (s.padding == "VALID") return {0, 0};
  if (s.padding == "EXPLICIT") return {s.explicit_pads[2 + 2 * axis], s.explicit_pads[3 + 2 * axis]};
  const int64_t out = (in + stride - 1) / stride;
  const int64_t total = std::max<int64_t>((out - 1) * stride + (k - 1) * dil + 1 - in, 0);
  return {total / 2, total - total / 2};  // the odd pixel goes after (bottom/right), as in TF
}

// x [N, H, W, C] float; w [O, C/groups, kh, kw] (torch layout); bias [O] or undefined; w2d [C, O]
// (defined for 1×1 filters). Tensors stay NHWC-contiguous throughout, as in TF.
at::Tensor conv_nhwc(const at::Tensor& x_in, const at::Tensor& w, const at::Tensor& w2d, const at::Tensor& bias,
                     const ConvSpec& s, int64_t groups, const std::string& what) {
  SMPLCAP_CHECK(x_in.dim() == 4, ConfigError, what, ": input must be 4-D NHWC, got shape ", x_in.sizes());
  SMPLCAP_CHECK(x_in.size(3) == w.size(1) * groups, ConfigError, what, ": input has ", x_in.size(3),
                " channels, the filter expects ", w.size(1) * groups);
  at::Tensor x = x_in.contiguous();
  auto ph = tf_pads(s, x.size(1), w.size(2), s.sh, s.dh, 0);
  auto pw = tf_pads(s, x.size(2), w.size(3), s.sw, s.dw, 1);
  const bool no_pad = ph[0] == 0 && ph[1] == 0 && pw[0] == 0 && pw[1] == 0;
  if (w2d.defined() && groups == 1 && s.sh == 1 && s.sw == 1 && no_pad) {
    // A 1×1 convolution is a matrix product over the pixels, [N·H·W, C] × [C, O] (as TF computes
    // it); at::conv2d would take its slow im2col path for these.
    auto flat = x.view({-1, x.size(3)});
    auto y = bias.defined() ? at::addmm(bias, flat, w2d) : at::mm(flat, w2d);
    return y.view({x.size(0), x.size(1), x.size(2), w2d.size(1)});
  }
  if (ph[0] != ph[1] || pw[0] != pw[1]) {
    // Asymmetric (SAME with an odd total): pad explicitly (NHWC: channels, width, height from the
    // last dimension); conv2d's padding is symmetric.
    x = at::constant_pad_nd(x, {0, 0, pw[0], pw[1], ph[0], ph[1]}, 0);
    ph = {0, 0};
    pw = {0, 0};
  }
  // The NCHW view of NHWC memory has channels-last strides: oneDNN runs on it without a copy and
  // returns channels-last, whose NHWC view is contiguous again.
  auto y = at::conv2d(x.permute({0, 3, 1, 2}), w, bias, at::IntArrayRef{s.sh, s.sw}, at::IntArrayRef{ph[0], pw[0]},
                      at::IntArrayRef{s.dh, s.dw}, groups);
  return y.permute({0, 2, 3, 1}).contiguous();
}

// TF filter → torch weight. Conv2D: [kh, kw, in, out] → [out, in, kh, kw]. Depthwise:
// [kh, kw, C, M] → [C·M, 1, kh, kw] (TF's output channel c·M + m is torch group c's m-th).
at::Tensor torch_filter(const at::Tensor& f, bool depthwise, const std::string& what) {
  SMPLCAP_CHECK(f.dim() == 4, ConfigError, what, ": filter must be 4-D, got shape ", f.sizes());
  auto ff = f.to(at::kFloat);
  if (!depthwise) return ff.permute({3, 2, 0, 1}).contiguous();
  return ff.permute({2, 3, 0, 1}).reshape({f.size(2) * f.size(3), 1, f.size(0), f.size(1)}).contiguous();
}

Fn build_conv(const NodeCtx& c, bool depthwise, bool fused) {
  const ConvSpec spec = conv_spec(c);
  const std::string what = c.what();
  enum class Act { None, Relu, Relu6, Elu, Sigmoid, LeakyRelu, Prelu };
  Act act = Act::None;
  bool has_bias = false;
  double alpha = 0.2;
  int64_t num_args = 0;
  if (fused) {
    const TfjsAttr& fo = c.attr("fused_ops");
    const auto& ops = fo.list_s;
    size_t k = 0;
    if (k < ops.size() && ops[k] == "BiasAdd") {
      has_bias = true;
      ++k;
    }
    if (k < ops.size()) {
      const std::string& a = ops[k++];
      if (a == "Relu") act = Act::Relu;
      else if (a == "Relu6") act = Act::Relu6;
      else if (a == "Elu") act = Act::Elu;
      else if (a == "Sigmoid") act = Act::Sigmoid;
      else if (a == "LeakyRelu") act = Act::LeakyRelu;
      else if (a == "Prelu") act = Act::Prelu;
      else throw FormatError(str(what, ": fused op '", a, "' is not supported (BiasAdd then Relu, Relu6, Elu, Sigmoid, LeakyRelu or Prelu)"));
    }
    SMPLCAP_CHECK(k == ops.size() && (has_bias || ops.empty() || act != Act::None), FormatError, what,
                  ": fused_ops [", [&] {
                    std::string s;
                    for (const auto& o : ops) s += (s.empty() ? "" : ", ") + o;
                    return s;
                  }(), "] is not supported (BiasAdd then one activation)");
    num_args = c.attr_int("num_args", int64_t(has_bias) + int64_t(act == Act::Prelu));
    SMPLCAP_CHECK(num_args == int64_t(has_bias) + int64_t(act == Act::Prelu), FormatError, what, ": num_args ",
                  num_args, " does not match fused_ops");
    if (act == Act::LeakyRelu) {
      const TfjsAttr* a = c.node.find("leakyrelu_alpha");
      if (a && a->kind == TfjsAttr::Kind::Float) alpha = a->f;
    }
  }
  c.need_inputs(2 + num_args, 2 + num_args);
  // Weights known at load are transposed once here.
  at::Tensor w_const = c.const_in[1] ? torch_filter(*c.const_in[1], depthwise, what) : at::Tensor();
  auto matrix = [depthwise](const at::Tensor& w) {  // [O, C, 1, 1] → [C, O] for the 1×1 product
    return !depthwise && w.size(2) == 1 && w.size(3) == 1 ? w.flatten(1).t().contiguous() : at::Tensor();
  };
  at::Tensor w2d_const = w_const.defined() ? matrix(w_const) : at::Tensor();
  return [=](const Tensors& in) -> Tensors {
    at::Tensor w = w_const.defined() ? w_const : torch_filter(in[1], depthwise, what);
    at::Tensor w2d = w_const.defined() ? w2d_const : matrix(w);
    at::Tensor x = in[0].scalar_type() == at::kFloat ? in[0] : in[0].to(at::kFloat);
    at::Tensor b = has_bias ? in[2].to(at::kFloat).reshape({-1}) : at::Tensor();
    const int64_t groups = depthwise ? x.size(3) : 1;
    at::Tensor y = conv_nhwc(x, w, w2d, b, spec, groups, what);
    switch (act) {  // in place: y is this step's own fresh tensor
      case Act::None: break;
      case Act::Relu: y.relu_(); break;
      case Act::Relu6: y.clamp_(0, 6); break;
      case Act::Elu: y = at::elu(y); break;
      case Act::Sigmoid: y = at::sigmoid(y); break;
      case Act::LeakyRelu: y = at::leaky_relu(y, alpha); break;
      case Act::Prelu: {
        const at::Tensor& a = in[2 + int64_t(has_bias)];
        y = at::relu(y) + a.to(at::kFloat) * at::clamp_max(y, 0);
        break;
      }
    }
    return {y};
  };
}

// ---- ResizeBilinear (tfjs-backend-cpu's kernel, in double precision) -------------------------

// For each output index: the two source indices and the fraction toward the second.
void resize_axis(int64_t in, int64_t out, bool align_corners, bool half_pixel, std::vector<int64_t>& lo,
                 std::vector<int64_t>& hi, std::vector<double>& frac) {
  const double eff_in = (align_corners && out > 1) ? in - 1 : in;
  const double eff_out = (align_corners && out > 1) ? out - 1 : out;
  const double ratio = eff_in / eff_out;
  lo.resize(out);
  hi.resize(out);
  frac.resize(out);
  for (int64_t r = 0; r < out; ++r) {
    const double src = half_pixel ? ratio * (r + 0.5) - 0.5 : ratio * r;
    const int64_t f = std::max<int64_t>(0, static_cast<int64_t>(std::floor(src)));
    lo[r] = std::min<int64_t>(f, in - 1);
    hi[r] = std::min<int64_t>(in - 1, static_cast<int64_t>(std::ceil(src)));
    hi[r] = std::max<int64_t>(hi[r], 0);
    frac[r] = src - f;  // may be < 0 before the first centre, where lo == hi (no effect)
  }
}

at::Tensor resize_bilinear(const at::Tensor& x, int64_t oh, int64_t ow, bool align_corners, bool half_pixel,
                           const std::string& what) {
  SMPLCAP_CHECK(x.dim() == 4, ConfigError, what, ": images must be 4-D NHWC, got shape ", x.sizes());
  SMPLCAP_CHECK(oh > 0 && ow > 0, ConfigError, what, ": size must be positive, got ", oh, "x", ow);
  std::vector<int64_t> r0, r1, c0, c1;
  std::vector<double> rf, cf;
  resize_axis(x.size(1), oh, align_corners, half_pixel, r0, r1, rf);
  resize_axis(x.size(2), ow, align_corners, half_pixel, c0, c1, cf);
  auto li = [](const std::vector<int64_t>& v) { return torch::tensor(v, torch::kLong); };
  auto ld = [](const std::vector<double>& v) { return torch::tensor(v, torch::kDouble); };
  auto xd = x.to(at::kDouble);
  auto top = xd.index_select(1, li(r0)), bot = xd.index_select(1, li(r1));
  auto cl = li(c0), cr = li(c1);
  auto colf = ld(cf).view({1, 1, ow, 1});
  auto tl = top.index_select(2, cl), tr = top.index_select(2, cr);
  auto bl = bot.index_select(2, cl), br = bot.index_select(2, cr);
  auto t = tl + (tr - tl) * colf;
  auto b = bl + (br - bl) * colf;
  auto y = t + (b - t) * ld(rf).view({1, oh, 1, 1});
  return y.to(at::kFloat);
}

// ---- the op table -------------------------------------------------------------------------------

Fn binary(const NodeCtx& c, at::Tensor (*f)(const at::Tensor&, const at::Tensor&)) {
  c.need_inputs(2, 2);
  return [f](const Tensors& in) -> Tensors { return {f(in[0], in[1])}; };
}

at::Tensor op_floordiv(const at::Tensor& a, const at::Tensor& b) { return at::div(a, b, "floor"); }
at::Tensor op_sqdiff(const at::Tensor& a, const at::Tensor& b) {
  auto d = at::sub(a, b);
  return d * d;
}
at::Tensor op_add(const at::Tensor& a, const at::Tensor& b) { return at::add(a, b); }
at::Tensor op_sub(const at::Tensor& a, const at::Tensor& b) { return at::sub(a, b); }
at::Tensor op_mul(const at::Tensor& a, const at::Tensor& b) { return at::mul(a, b); }
at::Tensor op_div(const at::Tensor& a, const at::Tensor& b) { return at::div(a, b); }
at::Tensor op_max(const at::Tensor& a, const at::Tensor& b) { return at::maximum(a, b); }
at::Tensor op_min(const at::Tensor& a, const at::Tensor& b) { return at::minimum(a, b); }

Fn unary(const NodeCtx& c, at::Tensor (*f)(const at::Tensor&)) {
  c.need_inputs(1, 1);
  return [f](const Tensors& in) -> Tensors { return {f(in[0])}; };
}
at::Tensor op_sigmoid(const at::Tensor& a) { return at::sigmoid(a); }
at::Tensor op_sqrt(const at::Tensor& a) { return at::sqrt(a); }
at::Tensor op_relu(const at::Tensor& a) { return at::relu(a); }
at::Tensor op_relu6(const at::Tensor& a) { return at::clamp(a, 0, 6); }
at::Tensor op_identity(const at::Tensor& a) { return a; }

// Builds the step function of `c.node`; FormatError for an op not in the table.
Fn build(const NodeCtx& c, int64_t* num_out) {
  const std::string& op = c.node.op;
  const std::string what = c.what();
  *num_out = 1;
  if (op == "Identity" || op == "StopGradient" || op == "Snapshot") return unary(c, op_identity);
  if (op == "AddV2" || op == "Add") return binary(c, op_add);
  if (op == "Sub") return binary(c, op_sub);
  if (op == "Mul") return binary(c, op_mul);
  if (op == "RealDiv") return binary(c, op_div);
  if (op == "FloorDiv") return binary(c, op_floordiv);
  if (op == "SquaredDifference") return binary(c, op_sqdiff);
  if (op == "Maximum") return binary(c, op_max);
  if (op == "Minimum") return binary(c, op_min);
  if (op == "Sigmoid") return unary(c, op_sigmoid);
  if (op == "Sqrt") return unary(c, op_sqrt);
  if (op == "Relu") return unary(c, op_relu);
  if (op == "Relu6") return unary(c, op_relu6);
  if (op == "Conv2D") return build_conv(c, false, false);
  if (op == "_FusedConv2D") return build_conv(c, false, true);
  if (op == "DepthwiseConv2dNative") return build_conv(c, true, false);
  if (op == "FusedDepthwiseConv2dNative") return build_conv(c, true, true);
  if (op == "Cast") {
    c.need_inputs(1, 1);
    const auto dst = tf_dtype(c.attr("DstT").type, what);
    // Float → int truncates toward zero in TF, TF.js and torch alike.
    return [dst](const Tensors& in) -> Tensors { return {in[0].to(dst)}; };
  }
  if (op == "ResizeBilinear") {
    c.need_inputs(2, 2);
    const bool ac = c.attr_bool("align_corners", false), hp = c.attr_bool("half_pixel_centers", false);
    SMPLCAP_CHECK(!(ac && hp), FormatError, what, ": align_corners and half_pixel_centers are both set");
    return [=](const Tensors& in) -> Tensors {
      auto size = int_values(in[1]);
      SMPLCAP_CHECK(size.size() == 2, ConfigError, what, ": size must hold 2 values");
      return {resize_bilinear(in[0].to(at::kFloat), size[0], size[1], ac, hp, what)};
    };
  }
  if (op == "ArgMax") {
    c.need_inputs(2, 2);
    const TfjsAttr* ot = c.node.find("output_type");
    const auto out_t = ot ? tf_dtype(ot->type, what) : at::kLong;
    return [=](const Tensors& in) -> Tensors {
      const int64_t axis = wrap_axis(scalar_int(in[1], what), in[0].dim(), what);
      return {at::argmax(in[0], axis).to(out_t)};  // first maximum on ties, as TF
    };
  }
  if (op == "GatherNd") {
    c.need_inputs(2, 2);
    return [=](const Tensors& in) -> Tensors {
      const at::Tensor& params = in[0];
      at::Tensor idx = in[1].to(at::kLong);
      SMPLCAP_CHECK(idx.dim() >= 1, ConfigError, what, ": indices must have rank >= 1");
      const int64_t k = idx.size(-1);
      SMPLCAP_CHECK(k <= params.dim(), ConfigError, what, ": index depth ", k, " > params rank ", params.dim());
      std::vector<int64_t> lead(params.sizes().begin(), params.sizes().begin() + k);
      std::vector<int64_t> rest(params.sizes().begin() + k, params.sizes().end());
      auto flat_idx = idx.reshape({-1, k});
      at::Tensor lin = torch::zeros({flat_idx.size(0)}, torch::kLong);
      for (int64_t d = 0; d < k; ++d) {
        auto col = flat_idx.select(1, d);
        SMPLCAP_CHECK(col.numel() == 0 || (col.min().item<int64_t>() >= 0 && col.max().item<int64_t>() < lead[d]),
                      ConfigError, what, ": index out of range in dimension ", d, " (size ", lead[d], ")");
        lin = lin * lead[d] + col;
      }
      std::vector<int64_t> flat_shape{-1};
      flat_shape.insert(flat_shape.end(), rest.begin(), rest.end());
      auto gathered = params.reshape(flat_shape).index_select(0, lin);
      std::vector<int64_t> out_shape(idx.sizes().begin(), idx.sizes().end() - 1);
      out_shape.insert(out_shape.end(), rest.begin(), rest.end());
      return {gathered.reshape(out_shape)};
    };
  }
  if (op == "Reshape") {
    c.need_inputs(2, 2);
    return [](const Tensors& in) -> Tensors { return {in[0].reshape(int_values(in[1]))}; };
  }
  if (op == "ExpandDims") {
    c.need_inputs(2, 2);
    return [=](const Tensors& in) -> Tensors {
      int64_t d = scalar_int(in[1], what);
      return {in[0].unsqueeze(wrap_axis(d, in[0].dim() + 1, what))};
    };
  }
  if (op == "Squeeze") {
    c.need_inputs(1, 1);
    auto dims = c.attr_ints("squeeze_dims", c.attr_ints("axis", {}));
    return [=](const Tensors& in) -> Tensors {
      const auto& x = in[0];
      std::vector<int64_t> keep;
      std::set<int64_t> drop;
      for (int64_t d : dims) drop.insert(wrap_axis(d, x.dim(), what));
      for (int64_t d = 0; d < x.dim(); ++d) {
        const bool squeeze = dims.empty() ? x.size(d) == 1 : drop.count(d) > 0;
        SMPLCAP_CHECK(!squeeze || x.size(d) == 1, ConfigError, what, ": cannot squeeze dimension ", d, " of size ", x.size(d));
        if (!squeeze) keep.push_back(x.size(d));
      }
      return {x.reshape(keep)};
    };
  }
  if (op == "Pack") {
    c.need_inputs(1);
    const int64_t axis = c.attr_int("axis", 0);
    return [=](const Tensors& in) -> Tensors { return {at::stack(in, wrap_axis(axis, in[0].dim() + 1, what))}; };
  }
  if (op == "Unpack") {
    c.need_inputs(1, 1);
    const int64_t axis = c.attr_int("axis", 0);
    const int64_t num = c.attr_int("num");
    SMPLCAP_CHECK(num >= 1, FormatError, what, ": num must be >= 1");
    *num_out = num;
    return [=](const Tensors& in) -> Tensors {
      const int64_t a = wrap_axis(axis, in[0].dim(), what);
      SMPLCAP_CHECK(in[0].size(a) == num, ConfigError, what, ": unstacks ", num, " values but the input has ",
                    in[0].size(a), " along axis ", a, " (shape ", in[0].sizes(), ")");
      auto parts = at::unbind(in[0], a);
      return Tensors(parts.begin(), parts.end());
    };
  }
  if (op == "ConcatV2") {
    c.need_inputs(2);
    return [=](const Tensors& in) -> Tensors {
      Tensors parts(in.begin(), in.end() - 1);
      return {at::cat(parts, wrap_axis(scalar_int(in.back(), what), parts[0].dim(), what))};
    };
  }
  std::string known;
  for (const auto& o : Graph::supported_ops()) known += (known.empty() ? "" : ", ") + o;
  throw FormatError(str(what, ": op '", op, "' is not supported by the graph executor (supported: ", known, ")"));
}

struct Ref {
  std::string node;
  int64_t index = 0;
  bool control = false;
};
Ref parse_ref(const std::string& s) {
  Ref r;
  std::string t = s;
  if (!t.empty() && t[0] == '^') {
    r.control = true;
    t = t.substr(1);
  }
  auto colon = t.rfind(':');
  if (colon != std::string::npos && colon + 1 < t.size() &&
      std::all_of(t.begin() + colon + 1, t.end(), [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); })) {
    r.index = std::stoll(t.substr(colon + 1));
    t = t.substr(0, colon);
  }
  r.node = t;
  return r;
}

}  // namespace

const std::vector<std::string>& Graph::supported_ops() {
  static const std::vector<std::string> ops = {
      "Const", "Placeholder", "Identity", "StopGradient", "Snapshot", "Cast", "AddV2", "Add", "Sub", "Mul",
      "RealDiv", "FloorDiv", "SquaredDifference", "Maximum", "Minimum", "Sigmoid", "Sqrt", "Relu", "Relu6",
      "Conv2D", "_FusedConv2D", "DepthwiseConv2dNative", "FusedDepthwiseConv2dNative", "ResizeBilinear", "ArgMax",
      "GatherNd", "Reshape", "ExpandDims", "Squeeze", "Pack", "Unpack", "ConcatV2"};
  return ops;
}

Graph::Graph(const io::TfjsGraph& g) : path_(g.path) {
  torch::NoGradGuard no_grad;
  std::map<std::string, size_t> index;
  for (size_t k = 0; k < g.nodes.size(); ++k) {
    SMPLCAP_CHECK(!index.count(g.nodes[k].name), FormatError, path_, ": node '", g.nodes[k].name, "' appears twice");
    index[g.nodes[k].name] = k;
  }
  // Topological order (iterative DFS; a grey node met again is a cycle).
  std::vector<int> state(g.nodes.size(), 0);  // 0 new, 1 on the stack, 2 done
  std::vector<size_t> order;
  for (size_t root = 0; root < g.nodes.size(); ++root) {
    if (state[root]) continue;
    std::vector<std::pair<size_t, size_t>> stack{{root, 0}};
    state[root] = 1;
    while (!stack.empty()) {
      auto& [n, next] = stack.back();
      const auto& node = g.nodes[n];
      if (next < node.inputs.size()) {
        Ref r = parse_ref(node.inputs[next++]);
        auto it = index.find(r.node);
        SMPLCAP_CHECK(it != index.end(), FormatError, path_, ": node '", node.name, "' reads '", r.node,
                      "', which is not in the graph");
        SMPLCAP_CHECK(state[it->second] != 1, FormatError, path_, ": the graph has a cycle through node '", r.node, "'");
        if (state[it->second] == 0) {
          state[it->second] = 1;
          stack.push_back({it->second, 0});
        }
      } else {
        state[n] = 2;
        order.push_back(n);
        stack.pop_back();
      }
    }
  }

  std::set<std::string> consumed;
  for (size_t n : order) {
    const auto& node = g.nodes[n];
    const std::string what = str(path_, ": node '", node.name, "' (", node.op, ")");
    std::vector<int64_t> in_slots;
    std::vector<const at::Tensor*> const_in;
    for (const auto& s : node.inputs) {
      Ref r = parse_ref(s);
      if (r.control) continue;  // control dependencies only order TF's execution
      consumed.insert(r.node);
      const int64_t nout = num_outputs_.at(r.node);
      SMPLCAP_CHECK(r.index >= 0 && r.index < nout, FormatError, what, " reads output ", r.index, " of '", r.node,
                    "', which has ", nout);
      const int64_t slot = first_slot_.at(r.node) + r.index;
      in_slots.push_back(slot);
      const_in.push_back(constants_[slot].defined() ? &constants_[slot] : nullptr);
    }
    const int64_t first = num_slots_;
    first_slot_[node.name] = first;
    if (node.op == "Const") {
      auto it = g.weights.find(node.name);
      SMPLCAP_CHECK(it != g.weights.end(), FormatError, what, " has no value in the weights manifest");
      num_outputs_[node.name] = 1;
      constants_.push_back(it->second);
      ++num_slots_;
      continue;
    }
    if (node.op == "Placeholder") {
      num_outputs_[node.name] = 1;
      constants_.emplace_back();
      ++num_slots_;
      input_names_.push_back(node.name);
      const TfjsAttr* sh = node.find("shape");
      input_shapes_.push_back(sh && sh->kind == TfjsAttr::Kind::Shape && !sh->unknown_rank ? sh->shape
                                                                                           : std::vector<int64_t>{});
      const TfjsAttr* dt = node.find("dtype");
      input_dtypes_.push_back(dt ? tf_dtype(dt->type, what) : at::kFloat);
      continue;
    }
    int64_t num_out = 1;
    NodeCtx ctx{node, path_, const_in};
    Fn fn = build(ctx, &num_out);
    num_outputs_[node.name] = num_out;
    num_slots_ += num_out;
    const bool all_const = !in_slots.empty() && std::all_of(const_in.begin(), const_in.end(), [](auto* p) { return p; });
    if (all_const) {
      Tensors in;
      for (auto* p : const_in) in.push_back(*p);
      Tensors out = fn(in);
      for (auto& t : out) constants_.push_back(t);
      ++num_folded_;
      continue;
    }
    for (int64_t k = 0; k < num_out; ++k) constants_.emplace_back();
    steps_.push_back(Step{node.name, node.op, in_slots, first, num_out, std::move(fn)});
  }

  for (const auto& s : g.signature_outputs) output_names_.push_back(parse_ref(s).node);
  if (output_names_.empty())
    for (size_t n : order)
      if (!consumed.count(g.nodes[n].name) && g.nodes[n].op != "Const") output_names_.push_back(g.nodes[n].name);
  for (const auto& o : output_names_)
    SMPLCAP_CHECK(first_slot_.count(o), FormatError, path_, ": signature output '", o, "' is not a node");
}

int64_t Graph::slot_of(const std::string& ref) const {
  Ref r = parse_ref(ref);
  auto it = first_slot_.find(r.node);
  SMPLCAP_CHECK(it != first_slot_.end(), ConfigError, path_, ": no node named '", r.node, "'");
  SMPLCAP_CHECK(r.index < num_outputs_.at(r.node), ConfigError, path_, ": node '", r.node, "' has no output ", r.index);
  return it->second + r.index;
}

std::vector<at::Tensor> Graph::run(const std::map<std::string, at::Tensor>& feeds,
                                   const std::vector<std::string>& outputs) const {
  torch::NoGradGuard no_grad;
  std::vector<at::Tensor> vals = constants_;
  for (size_t k = 0; k < input_names_.size(); ++k) {
    const auto& name = input_names_[k];
    auto it = feeds.find(name);
    SMPLCAP_CHECK(it != feeds.end(), ConfigError, path_, ": placeholder '", name, "' is not fed");
    at::Tensor x = it->second;
    const auto& shape = input_shapes_[k];
    bool ok = shape.empty() || static_cast<int64_t>(shape.size()) == x.dim();
    for (size_t d = 0; ok && d < shape.size(); ++d) ok = shape[d] < 0 || shape[d] == x.size(d);
    SMPLCAP_CHECK(ok, ConfigError, path_, ": placeholder '", name, "' takes shape ", at::IntArrayRef(shape),
                  " (-1 = any), got ", x.sizes());
    if (x.scalar_type() != input_dtypes_[k]) x = x.to(input_dtypes_[k]);
    vals[first_slot_.at(name)] = x.cpu();
  }
  std::vector<int64_t> out_slots;
  for (const auto& o : outputs.empty() ? output_names_ : outputs) out_slots.push_back(slot_of(o));

  // The steps the outputs need, and for each slot the last of them that reads it.
  std::vector<int64_t> producer(num_slots_, -1);
  for (size_t s = 0; s < steps_.size(); ++s)
    for (int64_t k = 0; k < steps_[s].num_out; ++k) producer[steps_[s].out + k] = static_cast<int64_t>(s);
  std::vector<char> need(steps_.size(), 0);
  std::vector<int64_t> todo;
  for (int64_t s : out_slots)
    if (producer[s] >= 0) todo.push_back(producer[s]);
  while (!todo.empty()) {
    int64_t s = todo.back();
    todo.pop_back();
    if (need[s]) continue;
    need[s] = 1;
    for (int64_t in : steps_[s].in)
      if (producer[in] >= 0 && !need[producer[in]]) todo.push_back(producer[in]);
  }
  std::vector<int64_t> last_use(num_slots_, -1);
  for (size_t s = 0; s < steps_.size(); ++s)
    if (need[s])
      for (int64_t in : steps_[s].in) last_use[in] = static_cast<int64_t>(s);
  std::vector<char> is_out(num_slots_, 0);
  for (int64_t s : out_slots) is_out[s] = 1;

  for (size_t s = 0; s < steps_.size(); ++s) {
    if (!need[s]) continue;
    const Step& st = steps_[s];
    Tensors in;
    in.reserve(st.in.size());
    for (int64_t i : st.in) in.push_back(vals[i]);
    Tensors out = st.fn(in);
    SMPLCAP_CHECK(static_cast<int64_t>(out.size()) == st.num_out, ConfigError, path_, ": node '", st.name,
                  "' made ", out.size(), " outputs, expected ", st.num_out);
    for (int64_t k = 0; k < st.num_out; ++k) vals[st.out + k] = std::move(out[k]);
    // Free what no later step reads (keeps the working set small, as TF.js's disposal does).
    for (int64_t i : st.in)
      if (last_use[i] == static_cast<int64_t>(s) && !is_out[i]) vals[i] = at::Tensor();
  }
  std::vector<at::Tensor> result;
  for (int64_t s : out_slots) result.push_back(vals[s]);
  return result;
}

std::vector<at::Tensor> Graph::run(const at::Tensor& input) const {
  SMPLCAP_CHECK(input_names_.size() == 1, ConfigError, path_, ": the graph has ", input_names_.size(),
                " placeholders; pass them by name");
  return run({{input_names_[0], input}});
}

}  // namespace smplcap::keypoints
