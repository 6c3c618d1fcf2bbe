// SPDX-License-Identifier: BSD-3-Clause
// torch.save's zip format (what torchvision's `.pth` files are): `<prefix>/data.pkl` is a protocol-2
// pickle of an OrderedDict of tensors; each tensor is `torch._utils._rebuild_tensor_v2(storage,
// offset, size, stride, requires_grad, hooks)` and each storage a persistent id
// ('storage', torch.<Type>Storage, key, location, numel) whose bytes are `<prefix>/data/<key>`.
// Read with the restricted unpickler: only these globals are allowed, nothing executes.
#include "nets/pth.h"

#include <torch/types.h>

#include <cstring>

#include "smplcap/core/error.h"
#include "smplcap/io/pickle.h"

namespace smplcap::nets::detail {

namespace {
c10::ScalarType storage_dtype(const std::string& name, const std::string& what) {
  static const std::map<std::string, c10::ScalarType> m = {
      {"FloatStorage", torch::kFloat},   {"DoubleStorage", torch::kDouble}, {"HalfStorage", torch::kHalf},
      {"BFloat16Storage", torch::kBFloat16}, {"LongStorage", torch::kLong}, {"IntStorage", torch::kInt},
      {"ShortStorage", torch::kShort},   {"CharStorage", torch::kChar},     {"ByteStorage", torch::kByte},
      {"BoolStorage", torch::kBool}};
  auto it = m.find(name);
  SMPLCAP_CHECK(it != m.end(), FormatError, what, ": unsupported storage type torch.", name);
  return it->second;
}

int64_t as_int(const io::PyValuePtr& v, const std::string& what) {
  SMPLCAP_CHECK(v && v->is(io::PyKind::Int), FormatError, what, ": expected an int in a tensor record, got ",
                io::describe(v));
  return v->integer;
}

std::vector<int64_t> as_ints(const io::PyValuePtr& v, const std::string& what) {
  SMPLCAP_CHECK(v && (v->is(io::PyKind::Tuple) || v->is(io::PyKind::List)), FormatError, what,
                ": expected a tuple of ints, got ", io::describe(v));
  std::vector<int64_t> out;
  for (const auto& i : v->items) out.push_back(as_int(i, what));
  return out;
}
}  // namespace

std::map<std::string, at::Tensor> read_pth(const io::ZipReader& zip, const std::string& path) {
  std::string prefix;
  for (const auto& n : zip.names()) {
    if (n.size() >= 9 && n.compare(n.size() - 9, 9, "/data.pkl") == 0) {
      prefix = n.substr(0, n.size() - 9);
      break;
    }
  }
  SMPLCAP_CHECK(!prefix.empty(), FormatError, path, ": no data.pkl in this torch.save archive");

  io::UnpicklerOptions opts;
  opts.default_globals(false);
  for (const char* s : {"FloatStorage", "DoubleStorage", "HalfStorage", "BFloat16Storage", "LongStorage", "IntStorage",
                        "ShortStorage", "CharStorage", "ByteStorage", "BoolStorage"})
    opts.extra_globals()[std::string("torch ") + s] = io::GlobalHandler{};
  // Empty OrderedDicts appear as backward hooks; the state dict itself is one too.
  opts.extra_globals()["collections OrderedDict"].reduce = [](const io::PyValuePtr&, const std::string&) {
    return io::PyValue::dict();
  };
  opts.extra_globals()["torch._utils _rebuild_tensor_v2"].reduce = [path](const io::PyValuePtr& args,
                                                                        const std::string& what) {
    SMPLCAP_CHECK(args && args->is(io::PyKind::Tuple) && args->items.size() >= 4, FormatError, path,
                  ": malformed _rebuild_tensor_v2 arguments: ", io::describe(args));
    const auto& storage = args->items[0];
    SMPLCAP_CHECK(storage && storage->is(io::PyKind::Array) && storage->tensor.defined(), FormatError, path,
                  ": tensor without a storage");
    const auto offset = as_int(args->items[1], path);
    const auto size = as_ints(args->items[2], path), stride = as_ints(args->items[3], path);
    SMPLCAP_CHECK(size.size() == stride.size(), FormatError, path, ": tensor size and stride differ in length");
    int64_t last = offset;
    for (size_t i = 0; i < size.size(); ++i) last += (size[i] - 1) * stride[i];
    SMPLCAP_CHECK(size.empty() || std::find(size.begin(), size.end(), 0) != size.end() ||
                      (offset >= 0 && last < storage->tensor.numel()),
                  FormatError, path, ": tensor view exceeds its storage");
    auto t = storage->tensor.as_strided(size, stride, offset).clone();
    return io::PyValue::array(t);
  };
  opts.persistent_load([&zip, &path, &prefix](const io::PyValuePtr& pid) {
    SMPLCAP_CHECK(pid && pid->is(io::PyKind::Tuple) && pid->items.size() >= 5 && pid->items[0]->is(io::PyKind::String) &&
                      pid->items[0]->str() == "storage",
                  FormatError, path, ": unsupported persistent id ", io::describe(pid));
    const auto& type = pid->items[1];
    SMPLCAP_CHECK(type && type->is(io::PyKind::Global), FormatError, path, ": storage type is ", io::describe(type));
    const auto dtype = storage_dtype(type->name, path);
    const std::string key = pid->items[2]->str();
    const int64_t numel = as_int(pid->items[4], path);
    const std::string bytes = zip.read(prefix + "/data/" + key);
    auto t = torch::empty({numel}, torch::TensorOptions().dtype(dtype));
    SMPLCAP_CHECK(int64_t(bytes.size()) == numel * int64_t(t.element_size()), FormatError, path, ": storage ", key,
                  " has ", bytes.size(), " bytes, expected ", numel * t.element_size());
    std::memcpy(t.data_ptr(), bytes.data(), bytes.size());
    return io::PyValue::array(t);
  });
  auto root = io::unpickle(zip.read(prefix + "/data.pkl"), path, opts);
  SMPLCAP_CHECK(root && root->is(io::PyKind::Dict), FormatError, path, ": expected a state dict, found ",
                io::describe(root));
  std::map<std::string, at::Tensor> out;
  for (const auto& [k, v] : root->entries) {
    SMPLCAP_CHECK(k && k->is(io::PyKind::String), FormatError, path, ": state dict key is ", io::describe(k));
    SMPLCAP_CHECK(v && v->is(io::PyKind::Array) && v->tensor.defined(), FormatError, path, ": '", k->str(),
                  "' is not a tensor but ", io::describe(v));
    out[k->str()] = v->tensor;
  }
  return out;
}

}  // namespace smplcap::nets::detail
