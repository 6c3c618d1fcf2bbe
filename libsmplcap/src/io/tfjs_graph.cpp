// SPDX-License-Identifier: BSD-3-Clause
// TensorFlow.js graph-model reader (io/tfjs_graph.h).
#include "smplcap/io/tfjs_graph.h"

#include <torch/types.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io_detail.h"
#include "json_number.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

namespace {

using nlohmann::json;

// RFC 4648 base64 (with or without padding): TF's JSON encodes `bytes` fields (AttrValue.s) so.
std::string base64_decode(const std::string& in, const std::string& what) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+' || c == '-') return 62;  // '-' / '_': the URL-safe alphabet protobuf also accepts
    if (c == '/' || c == '_') return 63;
    return -1;
  };
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    if (c == '=') break;
    int v = value(c);
    SMPLCAP_CHECK(v >= 0, FormatError, what, ": invalid base64 string '", in, "'");
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xFF);
    }
  }
  return out;
}

// GraphDef JSON writes int64 as strings ("1") and sometimes as numbers.
int64_t as_int(const json& v, const std::string& what) {
  if (v.is_number_integer()) {
    try {
      return detail::json_integer(v, what);
    } catch (const json::exception&) {
      throw FormatError(str(what, ": ", v.dump(), " does not fit an int64"));
    }
  }
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    size_t pos = 0;
    int64_t x = 0;
    try {
      x = std::stoll(s, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    SMPLCAP_CHECK(pos == s.size() && !s.empty(), FormatError, what, ": '", s, "' is not an integer");
    return x;
  }
  throw FormatError(str(what, ": expected an integer, got ", v.dump()));
}

double as_float(const json& v, const std::string& what) {
  if (v.is_number()) return v.get<double>();
  // proto3 JSON spells non-finite floats as strings.
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    if (s == "NaN") return std::nan("");
    if (s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<double>::infinity();
  }
  throw FormatError(str(what, ": expected a number, got ", v.dump()));
}

std::vector<int64_t> parse_shape(const json& s, bool* unknown_rank, const std::string& what) {
  SMPLCAP_CHECK(s.is_object(), FormatError, what, ": shape is not an object");
  std::vector<int64_t> dims;
  if (unknown_rank) *unknown_rank = s.value("unknownRank", false);
  if (s.contains("dim")) {
    SMPLCAP_CHECK(s["dim"].is_array(), FormatError, what, ": shape.dim is not a list");
    for (const auto& d : s["dim"]) dims.push_back(d.contains("size") ? as_int(d["size"], what) : 0);
  }
  return dims;
}

TfjsAttr parse_attr(const json& v, const std::string& what) {
  SMPLCAP_CHECK(v.is_object(), FormatError, what, ": attribute is not an object");
  TfjsAttr a;
  if (v.contains("list")) {
    a.kind = TfjsAttr::Kind::List;
    const auto& l = v["list"];
    SMPLCAP_CHECK(l.is_object(), FormatError, what, ": list is not an object");
    if (l.contains("i"))
      for (const auto& x : l["i"]) a.list_i.push_back(as_int(x, what));
    if (l.contains("f"))
      for (const auto& x : l["f"]) a.list_f.push_back(as_float(x, what));
    if (l.contains("s"))
      for (const auto& x : l["s"]) {
        SMPLCAP_CHECK(x.is_string(), FormatError, what, ": list.s holds a non-string");
        a.list_s.push_back(base64_decode(x.get<std::string>(), what));
      }
    if (l.contains("type"))
      for (const auto& x : l["type"]) {
        SMPLCAP_CHECK(x.is_string(), FormatError, what, ": list.type holds a non-string");
        a.list_type.push_back(x.get<std::string>());
      }
  } else if (v.contains("i")) {
    a.kind = TfjsAttr::Kind::Int;
    a.i = as_int(v["i"], what);
  } else if (v.contains("f")) {
    a.kind = TfjsAttr::Kind::Float;
    a.f = as_float(v["f"], what);
  } else if (v.contains("b")) {
    a.kind = TfjsAttr::Kind::Bool;
    SMPLCAP_CHECK(v["b"].is_boolean(), FormatError, what, ": b is not a boolean");
    a.b = v["b"].get<bool>();
  } else if (v.contains("s")) {
    a.kind = TfjsAttr::Kind::String;
    SMPLCAP_CHECK(v["s"].is_string(), FormatError, what, ": s is not a string");
    a.s = base64_decode(v["s"].get<std::string>(), what);
  } else if (v.contains("type")) {
    a.kind = TfjsAttr::Kind::Type;
    SMPLCAP_CHECK(v["type"].is_string(), FormatError, what, ": type is not a string");
    a.type = v["type"].get<std::string>();
  } else if (v.contains("shape")) {
    a.kind = TfjsAttr::Kind::Shape;
    a.shape = parse_shape(v["shape"], &a.unknown_rank, what);
  } else if (v.contains("tensor")) {
    a.kind = TfjsAttr::Kind::Tensor;
    const auto& t = v["tensor"];
    SMPLCAP_CHECK(t.is_object(), FormatError, what, ": tensor is not an object");
    a.type = t.value("dtype", std::string());
    if (t.contains("tensorShape")) a.shape = parse_shape(t["tensorShape"], nullptr, what);
  }
  return a;
}

struct WeightSpec {
  std::string name, dtype, qdtype;  // qdtype empty: not quantised
  std::vector<int64_t> shape;
  double scale = 1, min = 0;
};

int64_t dtype_size(const std::string& d) {
  if (d == "float32" || d == "int32") return 4;
  if (d == "float16" || d == "uint16") return 2;
  if (d == "uint8" || d == "bool") return 1;
  return 0;
}

at::Tensor decode_weight(const WeightSpec& w, const uint8_t* p, int64_t n) {
  const auto fopt = torch::TensorOptions().dtype(torch::kFloat32);
  if (w.qdtype.empty()) {
    if (w.dtype == "float32" || w.dtype == "int32") {
      auto t = torch::empty({n}, w.dtype == "float32" ? fopt : fopt.dtype(torch::kInt32));
      // The format is little-endian, as is every machine libtorch builds for here.
      if (n > 0) std::memcpy(t.data_ptr(), p, static_cast<size_t>(n) * 4);  // an empty tensor has no data
      return t.view(w.shape);
    }
    auto t = torch::empty({n}, torch::kBool);  // bool: one byte per value, nonzero = true
    auto* o = t.data_ptr<bool>();
    for (int64_t k = 0; k < n; ++k) o[k] = p[k] != 0;
    return t.view(w.shape);
  }
  if (w.qdtype == "float16") {
    auto t = torch::empty({n}, fopt);
    auto* o = t.data_ptr<float>();
    for (int64_t k = 0; k < n; ++k) {
      uint16_t h;
      std::memcpy(&h, p + 2 * k, 2);
      o[k] = half_to_float(h);
    }
    return t.view(w.shape);
  }
  // uint8/uint16 affine: tfjs computes v·scale + min in double, stores float32 (or rounds to int32).
  auto q = [&](int64_t k) -> double {
    if (w.qdtype == "uint8") return p[k];
    uint16_t h;
    std::memcpy(&h, p + 2 * k, 2);
    return h;
  };
  if (w.dtype == "float32") {
    auto t = torch::empty({n}, fopt);
    auto* o = t.data_ptr<float>();
    for (int64_t k = 0; k < n; ++k) o[k] = static_cast<float>(q(k) * w.scale + w.min);
    return t.view(w.shape);
  }
  auto t = torch::empty({n}, torch::kInt32);
  auto* o = t.data_ptr<int32_t>();
  // Math.round: halves toward +∞.
  for (int64_t k = 0; k < n; ++k) o[k] = static_cast<int32_t>(std::floor(q(k) * w.scale + w.min + 0.5));
  return t.view(w.shape);
}

std::vector<WeightSpec> parse_manifest(const json& m, const std::string& path, std::vector<std::string>* shard_paths) {
  SMPLCAP_CHECK(m.is_array(), FormatError, path, ": weightsManifest is not a list");
  std::vector<WeightSpec> specs;
  for (const auto& group : m) {
    SMPLCAP_CHECK(group.is_object() && group.contains("paths") && group["paths"].is_array() &&
                      group.contains("weights") && group["weights"].is_array(),
                  FormatError, path, ": a weightsManifest entry lacks 'paths' or 'weights'");
    for (const auto& p : group["paths"]) {
      SMPLCAP_CHECK(p.is_string(), FormatError, path, ": weightsManifest paths holds a non-string");
      if (shard_paths) shard_paths->push_back(p.get<std::string>());
    }
    for (const auto& w : group["weights"]) {
      SMPLCAP_CHECK(w.is_object() && w.contains("name") && w["name"].is_string(), FormatError, path,
                    ": a weight in weightsManifest has no name");
      WeightSpec s;
      s.name = w["name"].get<std::string>();
      const std::string what = str(path, ": weight '", s.name, "'");
      SMPLCAP_CHECK(w.contains("shape") && w["shape"].is_array(), FormatError, what, " has no shape list");
      for (const auto& d : w["shape"]) s.shape.push_back(as_int(d, what));
      SMPLCAP_CHECK(w.contains("dtype") && w["dtype"].is_string(), FormatError, what, " has no dtype");
      s.dtype = w["dtype"].get<std::string>();
      SMPLCAP_CHECK(s.dtype == "float32" || s.dtype == "int32" || s.dtype == "bool", FormatError, what,
                    " has dtype '", s.dtype, "' (supported: float32, int32, bool)");
      if (w.contains("quantization")) {
        const auto& q = w["quantization"];
        SMPLCAP_CHECK(q.is_object() && q.contains("dtype") && q["dtype"].is_string(), FormatError, what,
                      ": quantization without dtype");
        s.qdtype = q["dtype"].get<std::string>();
        if (s.qdtype == "uint8" || s.qdtype == "uint16") {
          SMPLCAP_CHECK(q.contains("scale") && q.contains("min"), FormatError, what, ": ", s.qdtype,
                        " quantization needs 'scale' and 'min'");
          s.scale = as_float(q["scale"], what);
          s.min = as_float(q["min"], what);
          SMPLCAP_CHECK(s.dtype != "bool", FormatError, what, ": bool weights cannot be quantised");
        } else if (s.qdtype == "float16") {
          SMPLCAP_CHECK(s.dtype == "float32", FormatError, what, ": float16 quantization of a ", s.dtype,
                        " weight (only float32 can be)");
        } else {
          throw FormatError(str(what, " has quantization dtype '", s.qdtype, "' (supported: uint8, uint16, float16)"));
        }
      }
      specs.push_back(std::move(s));
    }
  }
  return specs;
}

TfjsGraph from_json(const json& j, const std::string& bytes, const std::string& path) {
  SMPLCAP_CHECK(j.is_object(), FormatError, path, ": not a JSON object");
  TfjsGraph g;
  g.path = path;
  g.format = j.value("format", std::string());
  if (j.contains("generatedBy") && j["generatedBy"].is_string()) g.generated_by = j["generatedBy"];
  if (j.contains("convertedBy") && j["convertedBy"].is_string()) g.converted_by = j["convertedBy"];
  SMPLCAP_CHECK(g.format.empty() || g.format == "graph-model", FormatError, path, ": format is '", g.format,
                "', not a graph model (a layers model cannot be read)");
  SMPLCAP_CHECK(j.contains("modelTopology") && j["modelTopology"].is_object(), FormatError, path,
                ": no modelTopology object");
  const auto& topo = j["modelTopology"];
  SMPLCAP_CHECK(topo.contains("node") && topo["node"].is_array(), FormatError, path, ": modelTopology has no node list");
  for (const auto& n : topo["node"]) {
    SMPLCAP_CHECK(n.is_object() && n.contains("name") && n["name"].is_string(), FormatError, path,
                  ": a node has no name");
    TfjsNode node;
    node.name = n["name"].get<std::string>();
    const std::string what = str(path, ": node '", node.name, "'");
    SMPLCAP_CHECK(n.contains("op") && n["op"].is_string(), FormatError, what, " has no op");
    node.op = n["op"].get<std::string>();
    if (n.contains("input")) {
      SMPLCAP_CHECK(n["input"].is_array(), FormatError, what, ": input is not a list");
      for (const auto& in : n["input"]) {
        SMPLCAP_CHECK(in.is_string(), FormatError, what, ": input holds a non-string");
        node.inputs.push_back(in.get<std::string>());
      }
    }
    if (n.contains("attr")) {
      SMPLCAP_CHECK(n["attr"].is_object(), FormatError, what, ": attr is not an object");
      for (const auto& [k, v] : n["attr"].items()) node.attr[k] = parse_attr(v, str(what, " attribute '", k, "'"));
    }
    g.nodes.push_back(std::move(node));
  }
  if (j.contains("signature") && j["signature"].is_object()) {
    const auto& sig = j["signature"];
    for (const char* key : {"inputs", "outputs"}) {
      if (!sig.contains(key) || !sig[key].is_object()) continue;
      auto& out = std::string(key) == "inputs" ? g.signature_inputs : g.signature_outputs;
      for (const auto& [k, v] : sig[key].items()) out.push_back(v.is_object() && v.contains("name") ? v["name"].get<std::string>() : k);
    }
  }

  std::vector<WeightSpec> specs;
  if (j.contains("weightsManifest")) specs = parse_manifest(j["weightsManifest"], path, nullptr);
  // Byte total first, then decode: a manifest that disagrees with the shards is an error before
  // any tensor is allocated.
  std::vector<int64_t> counts;
  int64_t total = 0;
  for (const auto& s : specs) {
    const std::string what = str(path, ": weight '", s.name, "'");
    const int64_t item = dtype_size(s.qdtype.empty() ? s.dtype : s.qdtype);
    int64_t n = detail::checked_numel(s.shape, item, what);
    counts.push_back(n);
    SMPLCAP_CHECK(!__builtin_add_overflow(total, n * item, &total), FormatError, what, ": manifest too large");
    SMPLCAP_CHECK(total <= static_cast<int64_t>(bytes.size()), FormatError, what, " ends at byte ", total,
                  " but the weight shards hold only ", bytes.size(), " bytes");
  }
  SMPLCAP_CHECK(total == static_cast<int64_t>(bytes.size()), FormatError, path, ": the weights manifest describes ",
                total, " bytes but the weight shards hold ", bytes.size());
  g.weight_bytes = total;
  int64_t off = 0;
  const auto* base = reinterpret_cast<const uint8_t*>(bytes.data());
  for (size_t k = 0; k < specs.size(); ++k) {
    const auto& s = specs[k];
    SMPLCAP_CHECK(!g.weights.count(s.name), FormatError, path, ": weight '", s.name, "' appears twice in the manifest");
    g.weights[s.name] = decode_weight(s, base + off, counts[k]);
    off += counts[k] * dtype_size(s.qdtype.empty() ? s.dtype : s.qdtype);
  }
  return g;
}

json parse_json(const std::string& text, const std::string& path) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw FormatError(str(path, ": not valid JSON (", e.what(), ")"));
  }
}

// A json::exception the field checks did not foresee (a value of another JSON type deep inside)
// becomes the FormatError every reader gives.
template <typename F>
auto json_guard(const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const json::exception& e) {
    throw FormatError(str(path, ": a TF.js model.json of an unexpected structure (", e.what(), ")"));
  }
}

}  // namespace

const TfjsAttr* TfjsNode::find(const std::string& key) const {
  auto it = attr.find(key);
  return it == attr.end() ? nullptr : &it->second;
}

float half_to_float(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000) << 16;
  uint32_t exp = (h >> 10) & 0x1F;
  uint32_t mant = h & 0x3FF;
  uint32_t bits;
  if (exp == 0x1F) {
    bits = sign | 0x7F800000u | (mant << 13);  // inf / NaN
  } else if (exp != 0) {
    bits = sign | ((exp + 112) << 23) | (mant << 13);
  } else if (mant == 0) {
    bits = sign;
  } else {
    // Subnormal half: normalise into a float (which has room for it).
    exp = 113;
    while (!(mant & 0x400)) {
      mant <<= 1;
      --exp;
    }
    bits = sign | (exp << 23) | ((mant & 0x3FF) << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

TfjsGraph parse_tfjs_graph(const std::string& json_text, const std::string& weight_bytes, const std::string& path) {
  return json_guard(path, [&] { return from_json(parse_json(json_text, path), weight_bytes, path); });
}

TfjsGraph read_tfjs_graph(const std::string& model_json) {
  const json j = parse_json(read_file(model_json), model_json);
  std::vector<std::string> shards;
  if (j.is_object() && j.contains("weightsManifest"))
    json_guard(model_json, [&] { parse_manifest(j["weightsManifest"], model_json, &shards); });
  const auto dir = std::filesystem::path(model_json).parent_path();
  std::string bytes;
  for (const auto& s : shards) {
    SMPLCAP_CHECK(!std::filesystem::path(s).is_absolute(), FormatError, model_json, ": weight shard path '", s,
                  "' is absolute (shards are relative to model.json)");
    bytes += read_file((dir / s).string());
  }
  return json_guard(model_json, [&] { return from_json(j, bytes, model_json); });
}

}  // namespace smplcap::io
