// SPDX-License-Identifier: BSD-3-Clause
#include "reader_util.h"

#include <hdf5.h>
#include <torch/torch.h>

#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/core/log.h"

namespace fs = std::filesystem;

namespace smplcap::data::detail {

std::string resolve_file(const std::string& path, const std::vector<std::string>& candidates, const char* what) {
  if (fs::is_regular_file(path)) return path;
  SMPLCAP_CHECK(fs::exists(path), IoError, what, ": no such file or folder: ", path);
  std::string tried;
  for (const auto& c : candidates) {
    fs::path p = fs::path(path) / c;
    if (fs::is_regular_file(p)) return p.string();
    tried += " " + c;
  }
  throw IoError(str(what, ": none of", tried, " found in ", path));
}

Annotations finish(Annotations ann, const ReaderOptions& options) {
  const int64_t n = ann.size();
  if (!ann.has_2d.defined()) ann.has_2d = torch::ones({n}, torch::kBool);
  if (!options.image_root.empty()) ann.image_root = options.image_root;
  ann.validate();
  // Box from labelled keypoints where the file gave no centre/scale.
  {
    auto kp = ann.keypoints2d.accessor<float, 3>();
    auto c = ann.center.accessor<float, 2>();
    auto s = ann.scale.accessor<float, 1>();
    for (int64_t i = 0; i < n; ++i) {
      if (s[i] > 0) continue;
      float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
      for (int k = 0; k < kp.size(1); ++k) {
        if (kp[i][k][2] <= 0) continue;
        x0 = std::min(x0, kp[i][k][0]), x1 = std::max(x1, kp[i][k][0]);
        y0 = std::min(y0, kp[i][k][1]), y1 = std::max(y1, kp[i][k][1]);
      }
      if (x1 < x0) continue;
      c[i][0] = 0.5f * (x0 + x1), c[i][1] = 0.5f * (y0 + y1);
      s[i] = 1.2f * std::max(x1 - x0, y1 - y0) / 200.f;
    }
  }
  std::vector<int64_t> keep;
  keep.reserve(static_cast<size_t>(n));
  at::Tensor finite = torch::isfinite(ann.keypoints2d).flatten(1).all(1) & torch::isfinite(ann.keypoints3d).flatten(1).all(1) &
                      torch::isfinite(ann.pose).all(1) & torch::isfinite(ann.betas).all(1);
  auto fin = finite.accessor<bool, 1>();
  for (int64_t i = 0; i < n; ++i) {
    if (!fin[i]) {
      SMPLCAP_CHECK(options.skip_bad, FormatError, ann.source, ": sample ", i, " (", ann.image_paths[i],
                    ") has non-finite labels");
      continue;
    }
    if (options.check_images) {
      std::string img = ann.image_path(i);
      if (!fs::is_regular_file(img)) {
        SMPLCAP_CHECK(options.skip_bad, IoError, ann.source, ": sample ", i, ": image not found: ", img);
        continue;
      }
    }
    keep.push_back(i);
  }
  if (static_cast<int64_t>(keep.size()) == n) return ann;
  int64_t dropped = n - static_cast<int64_t>(keep.size());
  Annotations out = ann.select(torch::tensor(keep, torch::kLong));
  out.skipped += dropped;
  log_warning(ann.source, ": skipped ", dropped, " of ", n, " samples (bad labels or missing images)");
  return out;
}

// ---------------------------------------------------------------------------------------------
namespace {
struct H5Silence {
  H5E_auto2_t fn = nullptr;
  void* data = nullptr;
  H5Silence() {
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~H5Silence() { H5Eset_auto2(H5E_DEFAULT, fn, data); }
};
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};
}  // namespace

H5Reader::H5Reader(const std::string& path) : path_(path) {
  SMPLCAP_CHECK(fs::is_regular_file(path), IoError, "cannot open ", path, ": no such file");
  H5Silence quiet;
  SMPLCAP_CHECK(H5Fis_hdf5(path.c_str()) > 0, FormatError, path, ": not an HDF5 file");
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  SMPLCAP_CHECK(file_ >= 0, IoError, "cannot open HDF5 file ", path);
}
H5Reader::~H5Reader() {
  if (file_ >= 0) H5Fclose(file_);
}

bool H5Reader::has(const std::string& name) const {
  H5Silence quiet;
  return H5Lexists(file_, name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> H5Reader::keys() const {
  std::vector<std::string> out;
  H5Literate(
      file_, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* op) -> herr_t {
        static_cast<std::vector<std::string>*>(op)->push_back(name);
        return 0;
      },
      &out);
  return out;
}

at::Tensor H5Reader::read(const std::string& name) const {
  SMPLCAP_CHECK(has(name), FormatError, path_, ": missing dataset '", name, "'");
  Handle ds{H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose};
  SMPLCAP_CHECK(ds.id >= 0, FormatError, path_, ": '", name, "' is not a dataset");
  Handle type{H5Dget_type(ds.id), H5Tclose};
  H5T_class_t cls = H5Tget_class(type.id);
  SMPLCAP_CHECK(cls == H5T_FLOAT || cls == H5T_INTEGER, FormatError, path_, ": dataset '", name,
                "' is not numeric");
  Handle space{H5Dget_space(ds.id), H5Sclose};
  int rank = H5Sget_simple_extent_ndims(space.id);
  std::vector<hsize_t> dims(static_cast<size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
  std::vector<int64_t> shape(dims.begin(), dims.end());
  at::Tensor t = torch::empty(shape, torch::kDouble);
  if (t.numel() > 0) {
    herr_t rc = H5Dread(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data_ptr<double>());
    SMPLCAP_CHECK(rc >= 0, FormatError, path_, ": cannot read dataset '", name, "'");
  }
  return t;
}

std::vector<std::string> H5Reader::read_strings(const std::string& name) const {
  SMPLCAP_CHECK(has(name), FormatError, path_, ": missing dataset '", name, "'");
  Handle ds{H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose};
  Handle type{H5Dget_type(ds.id), H5Tclose};
  Handle space{H5Dget_space(ds.id), H5Sclose};
  int rank = H5Sget_simple_extent_ndims(space.id);
  std::vector<hsize_t> dims(static_cast<size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
  const size_t n = dims.empty() ? 1 : dims[0];
  std::vector<std::string> out;
  H5T_class_t cls = H5Tget_class(type.id);
  if (cls == H5T_STRING) {
    if (H5Tis_variable_str(type.id) > 0) {
      std::vector<char*> buf(n, nullptr);
      Handle mem{H5Tcopy(H5T_C_S1), H5Tclose};
      H5Tset_size(mem.id, H5T_VARIABLE);
      SMPLCAP_CHECK(H5Dread(ds.id, mem.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0, FormatError, path_,
                    ": cannot read strings '", name, "'");
      for (auto* p : buf) out.emplace_back(p ? p : "");
      H5Dvlen_reclaim(mem.id, space.id, H5P_DEFAULT, buf.data());
    } else {
      size_t len = H5Tget_size(type.id);
      std::vector<char> buf(n * len);
      Handle mem{H5Tcopy(type.id), H5Tclose};
      SMPLCAP_CHECK(H5Dread(ds.id, mem.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0, FormatError, path_,
                    ": cannot read strings '", name, "'");
      for (size_t i = 0; i < n; ++i) {
        std::string s(buf.data() + i * len, len);
        s.erase(std::find(s.begin(), s.end(), '\0'), s.end());
        out.push_back(s);
      }
    }
    return out;
  }
  // pose-hg-train's convert_annot.py writes names as [N, L] arrays of char codes.
  SMPLCAP_CHECK(cls == H5T_FLOAT || cls == H5T_INTEGER, FormatError, path_, ": dataset '", name,
                "' holds neither strings nor char codes");
  at::Tensor codes = read(name);
  if (codes.dim() == 1) codes = codes.unsqueeze(0);
  auto a = codes.accessor<double, 2>();
  for (int64_t i = 0; i < codes.size(0); ++i) {
    std::string s;
    for (int64_t j = 0; j < codes.size(1) && a[i][j] > 0; ++j) s.push_back(static_cast<char>(a[i][j]));
    out.push_back(s);
  }
  return out;
}

H5Writer::H5Writer(const std::string& path) : path_(path) {
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  SMPLCAP_CHECK(file_ >= 0, IoError, "cannot create HDF5 file ", path);
}
H5Writer::~H5Writer() { close(); }
void H5Writer::close() {
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
}

void H5Writer::write(const std::string& name, const at::Tensor& t) {
  at::Tensor d = t.to(torch::kDouble).contiguous();
  std::vector<hsize_t> dims(d.sizes().begin(), d.sizes().end());
  Handle space{H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose};
  Handle ds{H5Dcreate2(file_, name.c_str(), H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            H5Dclose};
  SMPLCAP_CHECK(ds.id >= 0, IoError, path_, ": cannot create dataset ", name);
  SMPLCAP_CHECK(H5Dwrite(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.data_ptr<double>()) >= 0,
                IoError, path_, ": cannot write dataset ", name);
}

void H5Writer::write_strings(const std::string& name, const std::vector<std::string>& s, size_t min_len) {
  size_t len = min_len;
  for (const auto& x : s) len = std::max(len, x.size());
  std::vector<char> buf(s.size() * len, '\0');
  for (size_t i = 0; i < s.size(); ++i) std::copy(s[i].begin(), s[i].end(), buf.begin() + static_cast<long>(i * len));
  hsize_t n = s.size();
  Handle type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, len);
  H5Tset_strpad(type.id, H5T_STR_NULLPAD);
  Handle space{H5Screate_simple(1, &n, nullptr), H5Sclose};
  Handle ds{H5Dcreate2(file_, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  SMPLCAP_CHECK(ds.id >= 0, IoError, path_, ": cannot create dataset ", name);
  if (n > 0)
    SMPLCAP_CHECK(H5Dwrite(ds.id, type.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0, IoError, path_,
                  ": cannot write dataset ", name);
}

void H5Writer::write_attribute(const std::string& name, const std::string& value) {
  Handle type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, std::max<size_t>(1, value.size()));
  Handle space{H5Screate(H5S_SCALAR), H5Sclose};
  Handle attr{H5Acreate2(file_, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  H5Awrite(attr.id, type.id, value.c_str());
}

}  // namespace smplcap::data::detail
