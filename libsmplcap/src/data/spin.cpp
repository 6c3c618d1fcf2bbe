// SPDX-License-Identifier: BSD-3-Clause
// SPIN-style preprocessed sets (.npz), the HMR/SPIN-style Human3.6M HDF5 layout, mocap parameter
// sets, and format dispatch (FORMATS.md §4).
#include <torch/types.h>

#include <filesystem>
#include <tuple>
#include <utility>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/mat.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"
#include "smplcap/io/npy.h"

namespace fs = std::filesystem;

namespace smplcap::data {

namespace {

const body::JointMap& map_for(int64_t j, const std::string& file, const char* key) {
  if (j == 24) return body::joint_map("spin24");
  if (j == 17) return body::joint_map("h36m17");
  if (j == 14) return body::joint_map("lsp");
  if (j == 19) return body::joint_map("keypoints");
  throw FormatError(str(file, ": '", key, "' has ", j, " joints; expected 24 (SPIN), 17 (H36M), 14 (LSP) or 19"));
}

// Builds Annotations from SPIN's arrays (float64 tensors by key) and image names.
Annotations from_spin_arrays(const std::map<std::string, at::Tensor>& a, const std::vector<std::string>& names,
                             const std::string& file, const std::string& dataset, const ReaderOptions& options) {
  const int64_t n = static_cast<int64_t>(names.size());
  Annotations ann = Annotations::zeros(n);
  ann.dataset = dataset;
  ann.source = file;
  ann.image_root = fs::path(file).parent_path().string();
  ann.image_paths = names;
  auto get = [&](const char* key) -> at::Tensor {
    auto it = a.find(key);
    if (it == a.end()) return at::Tensor();
    SMPLCAP_CHECK(it->second.dim() >= 1 && it->second.size(0) == n, FormatError, file, ": '", key, "' has ",
                  it->second.dim() ? it->second.size(0) : 0, " rows, 'imgname' ", n);
    return it->second.to(torch::kFloat);
  };
  if (auto c = get("center"); c.defined()) ann.center = c.reshape({n, 2});
  if (auto s = get("scale"); s.defined()) ann.scale = s.reshape({n});
  if (auto p = get("part"); p.defined()) {
    SMPLCAP_CHECK(p.dim() == 3 && (p.size(2) == 3 || p.size(2) == 2), FormatError, file, ": 'part' has shape ",
                  p.sizes(), ", expected [N, J, 3]");
    if (p.size(2) == 2) p = torch::cat({p, (p != 0).any(-1, true).to(torch::kFloat)}, -1);
    p.select(-1, 2).copy_((p.select(-1, 2) > 0).to(torch::kFloat));
    ann.keypoints2d = body::map_joints(p, map_for(p.size(1), file, "part"));
    ann.has_2d = (ann.keypoints2d.select(-1, 2) > 0).any(1);
  }
  if (auto s = get("S"); s.defined()) {
    SMPLCAP_CHECK(s.dim() == 3 && (s.size(2) == 4 || s.size(2) == 3), FormatError, file, ": 'S' has shape ",
                  s.sizes(), ", expected [N, J, 4]");
    if (s.size(2) == 3) s = torch::cat({s, torch::ones({n, s.size(1), 1})}, -1);
    // Millimetres (anibali-style exports) → metres: no body is 50 m from the camera.
    if (s.narrow(-1, 0, 3).abs().max().item<float>() > 50) s.narrow(-1, 0, 3).div_(1000);
    s.select(-1, 3).copy_((s.select(-1, 3) > 0).to(torch::kFloat));
    ann.keypoints3d = body::map_joints(s, map_for(s.size(1), file, "S"));
    ann.has_3d = (ann.keypoints3d.select(-1, 3) > 0).any(1);
  }
  at::Tensor pose = get("pose"), shape = get("shape");
  if (pose.defined()) {
    SMPLCAP_CHECK(pose.dim() == 2 && pose.size(1) >= 72, FormatError, file, ": 'pose' has shape ", pose.sizes(),
                  ", expected [N, 72]");
    ann.pose = pose.narrow(1, 0, 72).contiguous();
    if (shape.defined()) {
      SMPLCAP_CHECK(shape.dim() == 2 && shape.size(1) >= 10, FormatError, file, ": 'shape' has shape ",
                    shape.sizes(), ", expected [N, 10]");
      ann.betas = shape.narrow(1, 0, 10).contiguous();
    }
    at::Tensor has = get("has_smpl");
    ann.has_smpl = has.defined() ? has.reshape({n}) > 0 : torch::ones({n}, torch::kBool);
  }
  if (auto h = get("height"); h.defined()) {
    ann.height = h.reshape({n});
    ann.has_height = ann.height > 0;
  }
  return detail::finish(std::move(ann), options);
}

std::string dataset_from_stem(const std::string& file) {
  std::string stem = fs::path(file).stem().string();
  for (const char* known : {"lspet", "lsp", "mpii", "coco", "h36m", "mpi_inf_3dhp", "3dpw", "ipi"})
    if (stem.rfind(known, 0) == 0) return known == std::string("lspet") ? "lsp_ext" : known;
  return stem;
}

}  // namespace

Annotations read_spin_npz(const std::string& path, const ReaderOptions& options, const std::string& dataset) {
  SMPLCAP_CHECK(fs::is_regular_file(path), IoError, "SPIN npz: no such file: ", path);
  auto arrays = io::read_npz(path);
  auto it = arrays.find("imgname");
  SMPLCAP_CHECK(it != arrays.end() && it->second.is_string(), FormatError, path, ": no string array 'imgname'");
  std::vector<std::string> names = it->second.strings;
  std::map<std::string, at::Tensor> t;
  for (auto& [k, v] : arrays)
    if (!v.is_string()) t[k] = v.tensor.to(torch::kDouble);
  return from_spin_arrays(t, names, path, dataset.empty() ? dataset_from_stem(path) : dataset, options);
}

namespace {

// The 19 keypoints placed in SPIN's 24-joint layout: part [N, 24, 3] and S [N, 24, 4], zeros
// (visibility 0) for the SPIN joints without an LSP-14/face counterpart.
std::pair<at::Tensor, at::Tensor> to_spin24(const Annotations& ann) {
  const int64_t n = ann.size();
  const auto& m = body::joint_map("spin24");
  at::Tensor part = torch::zeros({n, 24, 3}, torch::kDouble), S = torch::zeros({n, 24, 4}, torch::kDouble);
  for (int k = 0; k < body::kNumKeypoints; ++k) {
    part.select(1, m.index[k]).copy_(ann.keypoints2d.select(1, k));
    S.select(1, m.index[k]).copy_(ann.keypoints3d.select(1, k));
  }
  return {part, S};
}

}  // namespace

void write_spin_npz(const Annotations& ann, const std::string& path) {
  const int64_t n = ann.size();
  at::Tensor part, S;
  std::tie(part, S) = to_spin24(ann);
  std::map<std::string, io::NpyArray> out;
  auto put = [&](const char* key, const at::Tensor& t) {
    io::NpyArray a;
    a.tensor = t.to(torch::kDouble).contiguous();
    a.shape = a.tensor.sizes().vec();
    a.descr = "<f8";
    out[key] = a;
  };
  io::NpyArray names;
  names.strings = ann.image_paths;
  names.shape = {n};
  size_t len = 1;
  for (const auto& s : ann.image_paths) len = std::max(len, s.size());
  names.descr = "<U" + std::to_string(len);
  out["imgname"] = names;
  put("center", ann.center);
  put("scale", ann.scale);
  put("part", part);
  if (ann.has_3d.any().item<bool>()) put("S", S);
  if (ann.has_smpl.any().item<bool>()) {
    put("pose", ann.pose);
    put("shape", ann.betas);
    put("has_smpl", ann.has_smpl);
  }
  if (ann.has_height.any().item<bool>()) put("height", ann.height);
  io::write_npz(path, out);
}

Annotations read_h36m(const std::string& path, const ReaderOptions& options) {
  if (file_extension(path) == ".npz") return read_spin_npz(path, options, "h36m");
  const std::string file = detail::resolve_file(path, {"annot/train.h5", "annot/valid.h5", "h36m_train.h5"}, "H36M");
  io::H5File h5(file);
  std::vector<std::string> names = h5.read_strings("imgname");
  std::map<std::string, at::Tensor> t;
  for (const char* key : {"center", "scale", "part", "S", "pose", "shape", "has_smpl", "height"})
    if (h5.has(key)) t[key] = h5.read(key).to(torch::kDouble);
  if (h5.has("visible") && t.count("part") && t["part"].size(-1) == 2)
    t["part"] = torch::cat({t["part"], h5.read("visible").to(torch::kDouble).unsqueeze(-1)}, -1);
  std::string dataset = dataset_from_stem(file);
  if (dataset == fs::path(file).stem().string()) dataset = "h36m";
  return from_spin_arrays(t, names, file, dataset, options);
}

void write_h36m_h5(const Annotations& ann, const std::string& path) {
  at::Tensor part, S;
  std::tie(part, S) = to_spin24(ann);
  // float64 arrays and fixed-length names, as SPIN's h5 files have them.
  io::H5File::create_atomic(path, [&](io::H5File& w) {
    const auto f64 = [](const at::Tensor& x) { return x.to(torch::kDouble); };
    w.write_strings("imgname", ann.image_paths, {}, 1);
    w.write("center", f64(ann.center));
    w.write("scale", f64(ann.scale));
    w.write("part", f64(part));
    w.write("S", f64(S));
    w.write("pose", f64(ann.pose));
    w.write("shape", f64(ann.betas));
    w.write("has_smpl", f64(ann.has_smpl));
    if (ann.has_height.any().item<bool>()) w.write("height", f64(ann.height));
  });
}

// ---------------------------------------------------------------------------------------------
MocapSet read_mocap(const std::string& path) {
  SMPLCAP_CHECK(fs::is_regular_file(path), IoError, "mocap: no such file: ", path);
  std::map<std::string, at::Tensor> t;
  if (file_extension(path) == ".npz") {
    for (auto& [k, v] : io::read_npz(path))
      if (!v.is_string()) t[k] = v.tensor.to(torch::kDouble);
  } else {
    io::H5File h5(path);
    for (const char* key : {"poses", "pose", "betas", "shape"})
      if (h5.has(key)) t[key] = h5.read(key).to(torch::kDouble);
  }
  MocapSet set;
  set.source = path;
  at::Tensor pose = t.count("poses") ? t["poses"] : t.count("pose") ? t["pose"] : at::Tensor();
  SMPLCAP_CHECK(pose.defined(), FormatError, path, ": no 'poses' or 'pose' array");
  SMPLCAP_CHECK(pose.dim() == 2 && pose.size(1) >= 72, FormatError, path, ": pose has shape ", pose.sizes(),
                ", expected [N, 72] (or more columns, of which the first 72 are used)");
  const int64_t n = pose.size(0);
  set.pose = pose.narrow(1, 0, 72).to(torch::kFloat).contiguous();
  at::Tensor betas = t.count("betas") ? t["betas"] : t.count("shape") ? t["shape"] : at::Tensor();
  if (!betas.defined()) {
    set.betas = torch::zeros({n, 10});
  } else {
    if (betas.dim() == 1) betas = betas.unsqueeze(0).expand({n, betas.size(0)});  // AMASS: one subject
    SMPLCAP_CHECK(betas.dim() == 2 && betas.size(0) == n && betas.size(1) >= 1, FormatError, path,
                  ": betas has shape ", betas.sizes(), ", expected [", n, ", 10]");
    set.betas = torch::zeros({n, 10});
    int64_t k = std::min<int64_t>(10, betas.size(1));
    set.betas.narrow(1, 0, k).copy_(betas.narrow(1, 0, k));
  }
  SMPLCAP_CHECK(torch::isfinite(set.pose).all().item<bool>() && torch::isfinite(set.betas).all().item<bool>(),
                FormatError, path, ": non-finite pose or shape values");
  return set;
}

void write_mocap(const MocapSet& set, const std::string& path) {
  if (file_extension(path) == ".npz") {
    io::write_npz(path, std::map<std::string, at::Tensor>{{"pose", set.pose.to(torch::kDouble)},
                                                         {"shape", set.betas.to(torch::kDouble)}});
    return;
  }
  io::H5File::create_atomic(path, [&](io::H5File& w) {
    w.write("pose", set.pose.to(torch::kDouble));
    w.write("shape", set.betas.to(torch::kDouble));
  });
}

// ---------------------------------------------------------------------------------------------
Annotations read_annotations(const std::string& path, const std::string& format, const ReaderOptions& options) {
  std::string f = format;
  if (f == "auto") {
    std::string file = path;
    if (fs::is_directory(path)) {
      // iPi-style: the folder is a sequence (motion.bvh) or holds sequence folders with one.
      bool ipi = fs::is_regular_file(fs::path(path) / "motion.bvh");
      for (const auto& e : fs::directory_iterator(path))
        if (!ipi && e.is_directory() && fs::is_regular_file(e.path() / "motion.bvh")) ipi = true;
      if (ipi) return read_ipi(path, options);
      for (const char* c : {"joints.mat", "annot/train.h5", "annot/valid.h5", "annotations/person_keypoints_train2017.json",
                            "mpii_human_pose_v1_u12_1.mat", "annot.mat"})
        if (fs::is_regular_file(fs::path(path) / c)) {
          file = (fs::path(path) / c).string();
          break;
        }
    }
    std::string ext = file_extension(file);
    if (ext == ".json") {
      f = "coco";
    } else if (ext == ".npz") {
      f = "spin";
    } else if (ext == ".h5" || ext == ".hdf5") {
      io::H5File h5(file);
      f = h5.has("visible") && !h5.has("S") ? "mpii" : "h36m";
    } else if (ext == ".mat") {
      f = "";
      for (const std::string& name : io::mat_variable_names(file)) {
        if (name == "joints") f = "lsp";
        if (name == "RELEASE") f = "mpii_mat";
        if (name == "annot2") f = "3dhp";
        if (!f.empty()) break;
      }
      SMPLCAP_CHECK(!f.empty(), FormatError, file, ": no 'joints', 'RELEASE' or 'annot2' variable");
    } else {
      throw FormatError(str(path, ": cannot tell the dataset format (expected .mat, .json, .h5 or .npz)"));
    }
    if (file != path) return read_annotations(file, f, options);
  }
  if (f == "lsp" || f == "lsp_ext") return read_lsp(path, options);
  if (f == "mpii") return file_extension(path) == ".mat" ? read_mpii_mat(path, options) : read_mpii_h5(path, options);
  if (f == "mpii_mat") return read_mpii_mat(path, options);
  if (f == "coco") return read_coco(path, options);
  if (f == "spin") return read_spin_npz(path, options);
  if (f == "h36m") return read_h36m(path, options);
  if (f == "3dhp" || f == "mpi_inf_3dhp") return read_mpi_inf_3dhp(path, options);
  if (f == "ipi") return read_ipi(path, options);
  throw ConfigError(str("unknown dataset format '", format, "'"));
}

}  // namespace smplcap::data
