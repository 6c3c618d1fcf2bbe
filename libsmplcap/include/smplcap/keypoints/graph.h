// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// A TF.js graph model (io/tfjs_graph.h) run on libtorch tensors: the ops MoveNet's graphs use,
/// with TensorFlow's semantics, so that the output equals TF.js's own execution of the same files
/// (tests/keypoints/movenet_tfjs_test.cpp checks it to 1e-4).
///
/// **Layout**: tensors keep TF's logical layout (NHWC images, [kh, kw, in, out] filters) and stay
/// NHWC-contiguous. A 1×1 convolution is the matrix product [N·H·W, C] × [C, O] (as TF computes
/// it); the others view the NHWC input as NCHW with channels-last strides (no copy) for at::conv2d
/// (oneDNN), whose channels-last result is NHWC-contiguous again. Filters are transposed at load.
/// **Padding**: VALID, EXPLICIT, and SAME as TF computes it: out = ⌈in / stride⌉, total padding
/// max((out − 1)·stride + (k − 1)·dilation + 1 − in, 0), of which ⌊total / 2⌋ goes on top/left and
/// the rest (one more when odd) on the bottom/right.
/// **ResizeBilinear**: TF's source coordinate (align_corners: (in − 1)/(out − 1)·r;
/// half_pixel_centers: in/out·(r + ½) − ½; else in/out·r), rows/columns clamped into the image,
/// interpolated in double precision as TF.js's CPU kernel does.
/// **Ops** (`supported_ops()`): Const, Placeholder, Identity, Cast, AddV2, Add, Sub, Mul, RealDiv,
/// FloorDiv, SquaredDifference, Maximum, Minimum, Sigmoid, Sqrt, Relu, Relu6, Conv2D, _FusedConv2D,
/// DepthwiseConv2dNative, FusedDepthwiseConv2dNative (fused ops: BiasAdd then Relu, Relu6, Elu,
/// Sigmoid, LeakyRelu or Prelu), ResizeBilinear, ArgMax, GatherNd, Reshape, ExpandDims, Squeeze,
/// Pack, Unpack, ConcatV2. A node with another op, another data_format than NHWC, or an attribute
/// missing is a FormatError naming the node, raised when the graph is built (not when it runs).
/// **Constant folding**: nodes whose inputs are all constants are evaluated once at load, with
/// the same kernels, so the output cannot change.
///
/// Example:
/// \code
///   auto graph = smplcap::keypoints::Graph(smplcap::io::read_tfjs_graph("movenet-lightning.json"));
///   at::Tensor y = graph.run(image_int32)[0];   // [1, 192, 192, 3] int32 → [1, 1, 17, 3]
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "smplcap/io/tfjs_graph.h"

namespace smplcap::keypoints {

/// A graph compiled for execution: steps in topological order over slots of tensors. Copying a
/// Graph shares nothing mutable (run() keeps its values on the stack), so one Graph may run on
/// several threads at once.
class Graph {
 public:
  /// Compiles every node (run() then executes only those its outputs need) and folds constants.
  /// The default outputs are the signature's, else the nodes no other node reads. FormatError (naming graph.path and the node) for an unknown
  /// op, a missing input or attribute, or a cycle.
  explicit Graph(const io::TfjsGraph& graph);

  /// Runs the graph. `feeds`: placeholder name → tensor (dtype as the placeholder declares it;
  /// others are cast). `outputs`: node names ("name" or "name:k"), default output_names().
  /// ConfigError when a placeholder is not fed or its shape contradicts the declared one.
  std::vector<at::Tensor> run(const std::map<std::string, at::Tensor>& feeds,
                              const std::vector<std::string>& outputs = {}) const;
  /// run() for a graph with one placeholder.
  std::vector<at::Tensor> run(const at::Tensor& input) const;

  /// Placeholder names, in file order, with their declared shapes (−1 = any) and dtypes.
  const std::vector<std::string>& input_names() const { return input_names_; }
  const std::vector<std::vector<int64_t>>& input_shapes() const { return input_shapes_; }
  /// The default outputs ("Identity", ...).
  const std::vector<std::string>& output_names() const { return output_names_; }
  /// Number of steps left after constant folding (and how many nodes were folded).
  int64_t num_steps() const { return static_cast<int64_t>(steps_.size()); }
  int64_t num_folded() const { return num_folded_; }
  /// Where the graph came from (for messages).
  const std::string& path() const { return path_; }

  /// The op names this executor knows.
  static const std::vector<std::string>& supported_ops();

  /// One compiled node: `fn` maps the input tensors to the outputs.
  struct Step {
    std::string name, op;
    std::vector<int64_t> in;   ///< input slots
    int64_t out = 0;           ///< first output slot (num_out consecutive slots)
    int64_t num_out = 1;
    std::function<std::vector<at::Tensor>(const std::vector<at::Tensor>&)> fn;
  };

 private:
  int64_t slot_of(const std::string& ref) const;

  std::string path_;
  std::vector<Step> steps_;
  std::vector<at::Tensor> constants_;           ///< per slot: the value when constant, else undefined
  std::map<std::string, int64_t> first_slot_;   ///< node name → its first output slot
  std::map<std::string, int64_t> num_outputs_;
  std::vector<std::string> input_names_;
  std::vector<std::vector<int64_t>> input_shapes_;
  std::vector<at::ScalarType> input_dtypes_;
  std::vector<std::string> output_names_;
  int64_t num_slots_ = 0;
  int64_t num_folded_ = 0;
};

}  // namespace smplcap::keypoints
