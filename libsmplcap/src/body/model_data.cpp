// SPDX-License-Identifier: BSD-3-Clause
// Model files → ModelData: the SMPL semantics (keys, shapes, parents) on top of io's generic
// array-dict readers for .pkl / .npz / .h5.
#include "smplcap/body/model_data.h"

#include <torch/types.h>

#include <map>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/array_dict.h"

namespace smplcap::body {
namespace {

std::string shape_str(const at::Tensor& t) { return smplcap::str(t.sizes()); }

void check_finite(const at::Tensor& t, const std::string& src, const char* key) {
  if (!t.defined() || !t.is_floating_point()) return;
  SMPLCAP_CHECK(torch::isfinite(t).all().item<bool>(), FormatError, src, ": key '", key,
                "' contains NaN or infinite values");
}

}  // namespace

std::vector<int64_t> ModelData::parents() const {
  auto row = kintree_table.select(0, 0).to(torch::kLong).contiguous();
  std::vector<int64_t> p(row.data_ptr<int64_t>(), row.data_ptr<int64_t>() + row.numel());
  if (!p.empty()) p[0] = -1;
  return p;
}

void ModelData::validate() const {
  const std::string& src = source.empty() ? std::string("<model in memory>") : source;
  auto need = [&](const at::Tensor& t, const char* key, const char* what) {
    SMPLCAP_CHECK(t.defined(), FormatError, src, ": missing key '", key, "' (", what, ")");
  };
  need(v_template, "v_template", "[N, 3] template vertices");
  need(shapedirs, "shapedirs", "[N, 3, S] shape directions");
  need(posedirs, "posedirs", "[N, 3, 9(J-1)] pose directions");
  need(J_regressor, "J_regressor", "[J, N] joint regressor");
  need(weights, "weights", "[N, J] skinning weights");
  need(kintree_table, "kintree_table", "[2, J] kinematic tree");
  need(faces, "f", "[F, 3] faces");
  SMPLCAP_CHECK(v_template.dim() == 2 && v_template.size(1) == 3 && v_template.size(0) > 0, FormatError, src,
                ": key 'v_template' must be [N, 3], got ", shape_str(v_template));
  const int64_t N = v_template.size(0);
  // J: the kinematic tree's joints, against which every per-joint key is checked.
  SMPLCAP_CHECK(kintree_table.dim() == 2 && kintree_table.size(0) == 2 && kintree_table.size(1) >= 1, FormatError, src,
                ": key 'kintree_table' must be [2, J] (parent and joint id of each joint), got ", shape_str(kintree_table));
  const int64_t J = kintree_table.size(1);
  SMPLCAP_CHECK(weights.dim() == 2 && weights.size(0) == N && weights.size(1) == J, FormatError, src,
                ": key 'weights' must be [N=", N, ", J=", J, "] (J: the joints of 'kintree_table'), got ",
                shape_str(weights));
  SMPLCAP_CHECK(shapedirs.dim() == 3 && shapedirs.size(0) == N && shapedirs.size(1) == 3, FormatError, src,
                ": key 'shapedirs' must be [N=", N, ", 3, S], got ", shape_str(shapedirs));
  SMPLCAP_CHECK(posedirs.dim() == 3 && posedirs.size(0) == N && posedirs.size(1) == 3 &&
                    posedirs.size(2) == 9 * (J - 1),
                FormatError, src, ": key 'posedirs' must be [N=", N, ", 3, ", 9 * (J - 1), "], got ",
                shape_str(posedirs));
  SMPLCAP_CHECK(J_regressor.dim() == 2 && J_regressor.size(0) == J && J_regressor.size(1) == N, FormatError,
                src, ": key 'J_regressor' must be [J=", J, ", N=", N, "], got ", shape_str(J_regressor));
  SMPLCAP_CHECK(faces.dim() == 2 && faces.size(1) == 3, FormatError, src, ": key 'f' must be [F, 3], got ",
                shape_str(faces));
  if (faces.numel() > 0) {
    auto f = faces.to(torch::kLong);
    SMPLCAP_CHECK(f.min().item<int64_t>() >= 0 && f.max().item<int64_t>() < N, FormatError, src,
                  ": key 'f' has vertex indices outside [0, ", N, ")");
  }
  if (cocoplus_regressor.defined()) {
    SMPLCAP_CHECK(cocoplus_regressor.dim() == 2 && cocoplus_regressor.size(0) == 19 &&
                      cocoplus_regressor.size(1) == N,
                  FormatError, src, ": key 'cocoplus_regressor' must be [19, N=", N, "], got ",
                  shape_str(cocoplus_regressor));
  }
  auto p = parents();
  for (int64_t i = 1; i < J; ++i) {
    SMPLCAP_CHECK(p[i] >= 0 && p[i] < i, FormatError, src, ": key 'kintree_table': parent of joint ", i, " is ",
                  p[i], "; expected a joint index below ", i, " (parents before children)");
  }
  check_finite(v_template, src, "v_template");
  check_finite(shapedirs, src, "shapedirs");
  check_finite(posedirs, src, "posedirs");
  check_finite(J_regressor, src, "J_regressor");
  check_finite(weights, src, "weights");
  check_finite(cocoplus_regressor, src, "cocoplus_regressor");
}

ModelData load_model_data(const std::string& path) {
  auto arrays = io::read_array_dict(path);
  auto get = [&](const char* key) -> at::Tensor {
    auto it = arrays.find(key);
    return it == arrays.end() ? at::Tensor() : it->second;
  };
  auto real = [&](const char* key) {
    auto t = get(key);
    return t.defined() ? t.to(torch::kDouble).contiguous() : t;
  };
  ModelData m;
  m.source = path;
  m.v_template = real("v_template");
  m.shapedirs = real("shapedirs");
  m.posedirs = real("posedirs");
  m.J_regressor = real("J_regressor");
  m.weights = real("weights");
  m.cocoplus_regressor = real("cocoplus_regressor");
  // HMR reads cocoplus as [N, 19] after .T; accept either orientation.
  if (m.cocoplus_regressor.defined() && m.cocoplus_regressor.dim() == 2 && m.cocoplus_regressor.size(0) != 19 &&
      m.cocoplus_regressor.size(1) == 19)
    m.cocoplus_regressor = m.cocoplus_regressor.t().contiguous();
  auto kt = get("kintree_table");
  if (kt.defined()) {
    // Official files store the root's parent as 4294967295 (uint32 −1); parents() resets it.
    m.kintree_table = kt.to(torch::kLong).contiguous();
  }
  auto f = get("f");
  if (f.defined()) {
    SMPLCAP_CHECK(!f.is_floating_point() || (f == f.round()).all().item<bool>(), FormatError, path,
                  ": key 'f' must hold integer vertex indices");
    m.faces = f.to(torch::kLong).contiguous();
  }
  m.validate();
  return m;
}

void save_model_data(const ModelData& model, const std::string& path) {
  model.validate();
  std::map<std::string, at::Tensor> arrays = {
      {"v_template", model.v_template}, {"shapedirs", model.shapedirs}, {"posedirs", model.posedirs},
      {"J_regressor", model.J_regressor}, {"weights", model.weights},
      {"f", model.faces.to(torch::kLong)},
  };
  // kintree_table as the official file has it: root parent written as uint32 −1 (4294967295).
  auto kt = model.kintree_table.to(torch::kLong).clone();
  kt[0][0] = static_cast<int64_t>(4294967295LL);
  arrays["kintree_table"] = kt;
  // Rest joints J (as in the official file), regressed from the template.
  arrays["J"] = torch::matmul(model.J_regressor.to(torch::kDouble), model.v_template.to(torch::kDouble));
  if (model.cocoplus_regressor.defined()) arrays["cocoplus_regressor"] = model.cocoplus_regressor;
  io::write_array_dict(path, arrays);
}

void convert_model(const std::string& src, const std::string& dst) { save_model_data(load_model_data(src), dst); }

}  // namespace smplcap::body
