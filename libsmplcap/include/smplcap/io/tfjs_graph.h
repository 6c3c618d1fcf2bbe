// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// TensorFlow.js graph models (`model.json` + weight shards `*.bin`, the format `tensorflowjs_converter
/// --output_format tfjs_graph_model` writes): the graph's nodes with their attributes, and the
/// weights decoded into CPU tensors. Only the format lives here; running a graph is
/// keypoints/graph.h.
///
/// `model.json` holds `modelTopology.node[]` (TF's GraphDef as JSON: `name`, `op`, `input[]`,
/// `attr` of AttrValues `{i|f|b|s|type|shape|list|tensor}`; `s` is base64) and
/// `weightsManifest[]` (`paths[]` of shards, concatenated in order, and `weights[]`:
/// `name`, `shape`, `dtype` float32|int32|bool, optional `quantization` {dtype uint8|uint16 with
/// `scale` and `min`, or float16}). Decoding follows tfjs-core's io_utils.decodeWeights: float16
/// → float32 exactly; uint8/uint16 → q·scale + min (as float32; rounded for int32 weights).
///
/// Errors: a file that cannot be read is an IoError; malformed JSON, a missing or mistyped key, an
/// unknown dtype or quantisation, or a manifest whose byte total differs from the shards' size is
/// a FormatError naming the file and the node or weight. Sizes are checked before allocating.
///
/// Example:
/// \code
///   auto g = smplcap::io::read_tfjs_graph(models + "/movenet-lightning.json");
///   for (const auto& n : g.nodes) std::cout << n.name << " " << n.op << "\n";
///   at::Tensor w = g.weights.at(g.nodes[1].name);   // the Const node's value
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace smplcap::io {

/// One TF AttrValue as model.json has it. Lists keep each kind in its own vector (a TF list
/// holds one kind); `kind` says which field is set.
struct TfjsAttr {
  enum class Kind { Int, Float, Bool, String, Type, Shape, List, Tensor, Other };
  Kind kind = Kind::Other;
  int64_t i = 0;
  double f = 0;
  bool b = false;
  std::string s;                    ///< decoded from base64 (e.g. "SAME", "NHWC", "BiasAdd")
  std::string type;                 ///< "DT_FLOAT", "DT_INT32", ... (also a tensor's dtype)
  std::vector<int64_t> shape;       ///< Shape (−1 = unknown dim), or a Tensor's shape
  bool unknown_rank = false;        ///< Shape with unknown rank
  std::vector<int64_t> list_i;      ///< List of ints
  std::vector<double> list_f;       ///< List of floats
  std::vector<std::string> list_s;  ///< List of strings (decoded)
  std::vector<std::string> list_type;
};

/// One node of the graph.
struct TfjsNode {
  std::string name;
  std::string op;                      ///< "Const", "Placeholder", "_FusedConv2D", ...
  std::vector<std::string> inputs;     ///< "node", "node:k" (k-th output) or "^node" (control)
  std::map<std::string, TfjsAttr> attr;
  /// The attribute `key`, or nullptr.
  const TfjsAttr* find(const std::string& key) const;
};

/// A whole graph model: nodes in file order and every manifest weight by name.
struct TfjsGraph {
  std::string path;                           ///< the model.json it was read from
  std::string format;                         ///< "graph-model"
  std::string generated_by, converted_by;
  std::vector<TfjsNode> nodes;
  /// Weight name → CPU tensor (float32, int32 or bool) of the manifest's shape.
  std::map<std::string, at::Tensor> weights;
  /// Signature inputs/outputs as "name:k" (e.g. "input:0", "Identity:0"), when the file has them.
  std::vector<std::string> signature_inputs, signature_outputs;
  /// Total bytes of the weight shards.
  int64_t weight_bytes = 0;
};

/// Reads `model_json` and its weight shards (paths relative to its folder). See the file
/// comment for the errors.
TfjsGraph read_tfjs_graph(const std::string& model_json);

/// The same from the file's text and its shards' concatenated bytes (`path` only names the source
/// in error messages): the parser on its own, for tests and for models not on disk.
TfjsGraph parse_tfjs_graph(const std::string& json_text, const std::string& weight_bytes, const std::string& path);

/// IEEE half → float (exact; subnormals, infinities and NaN included).
float half_to_float(uint16_t h);

}  // namespace smplcap::io
