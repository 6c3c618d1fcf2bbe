// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/hdf5.h"

#include <hdf5.h>
#include <torch/types.h>

#include <filesystem>
#include <mutex>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "io_detail.h"

namespace smplcap::io {

namespace {

/// Turns off HDF5's automatic error printing once; failures are reported through return codes.
void silence_hdf5() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

/// Owns one HDF5 identifier.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Hid() { reset(); }
  Hid(Hid&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

std::string norm(const std::string& p) {
  if (p.empty() || p == "/") return "/";
  return p[0] == '/' ? p : "/" + p;
}

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}

herr_t collect_attr(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}

hid_t native_type_for(c10::ScalarType t) {
  switch (t) {
    case at::kFloat: return H5T_NATIVE_FLOAT;
    case at::kDouble: return H5T_NATIVE_DOUBLE;
    case at::kChar: return H5T_NATIVE_INT8;
    case at::kByte: return H5T_NATIVE_UINT8;
    case at::kBool: return H5T_NATIVE_UINT8;
    case at::kShort: return H5T_NATIVE_INT16;
    case at::kInt: return H5T_NATIVE_INT32;
    case at::kLong: return H5T_NATIVE_INT64;
    default: return -1;
  }
}

std::vector<int64_t> space_dims(hid_t space) {
  int nd = H5Sget_simple_extent_ndims(space);
  if (nd <= 0) return {};
  std::vector<hsize_t> d(static_cast<size_t>(nd));
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return std::vector<int64_t>(d.begin(), d.end());
}

/// The bytes a dataset's declared shape needs against the bytes the file stores for it, checked
/// before allocating: unfiltered data is no larger than its storage, deflated data at most 1032
/// times it. Up to 1 MiB may be unstored (the fill values of a dataset that was never written).
void check_storage(hid_t dset, uint64_t numel, uint64_t item, const std::string& where) {
  uint64_t need = 0;
  SMPLCAP_CHECK(!__builtin_mul_overflow(numel, item, &need), FormatError, where, ": dataset too large to read");
  if (need <= (uint64_t(1) << 20)) return;
  const uint64_t stored = H5Dget_storage_size(dset);
  Hid plist(H5Dget_create_plist(dset), H5Pclose);
  const bool filtered = !plist.ok() || H5Pget_nfilters(plist.get()) != 0;
  const uint64_t most = !filtered ? stored : stored > (uint64_t(1) << 50) ? ~uint64_t(0) : stored * 1032;
  SMPLCAP_CHECK(need <= most, FormatError, where, ": its shape needs ", need, " bytes, but the file stores ", stored,
                filtered ? " compressed" : "", " bytes for it (corrupt file?)");
}

std::vector<int64_t> checked_dims(hid_t space, uint64_t& numel, const std::string& where) {
  std::vector<int64_t> dims = space_dims(space);
  numel = static_cast<uint64_t>(detail::checked_numel(dims, 8, where));  // 8: the widest item read
  return dims;
}

/// Decodes fixed-length string items of `size` bytes.
std::vector<std::string> split_fixed(const std::vector<char>& buf, size_t n, size_t size, H5T_str_t pad) {
  std::vector<std::string> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const char* p = buf.data() + i * size;
    size_t len = 0;
    while (len < size && p[len] != '\0') ++len;
    if (pad == H5T_STR_SPACEPAD)
      while (len > 0 && p[len - 1] == ' ') --len;
    out.emplace_back(p, len);
  }
  return out;
}

/// Reads string data from a dataset or attribute of file type `ftype`.
template <typename ReadFn>
std::vector<std::string> read_string_data(hid_t ftype, size_t n, ReadFn&& read, hid_t space,
                                          const std::string& where) {
  if (H5Tis_variable_str(ftype) > 0) {
    Hid mtype(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mtype.get(), H5T_VARIABLE);
    H5Tset_cset(mtype.get(), H5Tget_cset(ftype));
    std::vector<char*> ptrs(n, nullptr);
    SMPLCAP_CHECK(read(mtype.get(), ptrs.data()) >= 0, FormatError, where, ": cannot read the strings");
    std::vector<std::string> out;
    out.reserve(n);
    for (char* p : ptrs) out.emplace_back(p ? p : "");
    if (space >= 0) {
      H5Dvlen_reclaim(mtype.get(), space, H5P_DEFAULT, ptrs.data());
    } else {
      for (char* p : ptrs) H5free_memory(p);
    }
    return out;
  }
  const size_t size = H5Tget_size(ftype);
  SMPLCAP_CHECK(size > 0, FormatError, where, ": string type of size 0");
  Hid mtype(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mtype.get(), size);
  H5T_str_t pad = H5Tget_strpad(ftype);
  H5Tset_strpad(mtype.get(), pad == H5T_STR_ERROR ? H5T_STR_NULLPAD : pad);
  H5Tset_cset(mtype.get(), H5Tget_cset(ftype));
  std::vector<char> buf(n * size + 1, '\0');
  SMPLCAP_CHECK(read(mtype.get(), buf.data()) >= 0, FormatError, where, ": cannot read the strings");
  return split_fixed(buf, n, size, pad);
}

}  // namespace

H5File::H5File(const std::string& path, Mode mode) : path_(path), writable_(mode == Mode::Truncate) {
  silence_hdf5();
  if (mode == Mode::Read) {
    std::error_code ec;
    SMPLCAP_CHECK(std::filesystem::exists(path, ec), IoError, path, ": no such file");
    SMPLCAP_CHECK(!std::filesystem::is_directory(path, ec), IoError, path, ": is a folder, expected a file");
    htri_t is = H5Fis_hdf5(path.c_str());
    SMPLCAP_CHECK(is > 0, FormatError, path, ": not an HDF5 file");
    id_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    // The signature is there (H5Fis_hdf5) and the file readable, so a failure here is its content.
    SMPLCAP_CHECK(id_ >= 0, FormatError, path, ": a damaged or truncated HDF5 file (it has HDF5's signature, but "
                  "libhdf5 cannot open it; ", std::filesystem::file_size(path, ec), " bytes)");
  } else {
    std::error_code ec;
    std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    id_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    SMPLCAP_CHECK(id_ >= 0, IoError, path, ": cannot create the HDF5 file");
  }
}

H5File::~H5File() {
  try {
    close();
  } catch (...) {
  }
}

H5File::H5File(H5File&& o) noexcept : path_(std::move(o.path_)), id_(o.id_), writable_(o.writable_) { o.id_ = -1; }

H5File& H5File::operator=(H5File&& o) noexcept {
  if (this != &o) {
    try {
      close();
    } catch (...) {
    }
    path_ = std::move(o.path_);
    id_ = o.id_;
    writable_ = o.writable_;
    o.id_ = -1;
  }
  return *this;
}

void H5File::close() {
  if (id_ < 0) return;
  hid_t id = id_;
  id_ = -1;
  if (writable_) {
    herr_t f = H5Fflush(id, H5F_SCOPE_GLOBAL);
    herr_t c = H5Fclose(id);
    SMPLCAP_CHECK(f >= 0 && c >= 0, IoError, path_, ": cannot finish writing the HDF5 file (disk full?)");
  } else {
    H5Fclose(id);
  }
}

void H5File::create_atomic(const std::string& path, const std::function<void(H5File&)>& fill) {
  write_atomically(path, [&](const std::string& tmp) {
    H5File f(tmp, Mode::Truncate);
    f.path_ = path;  // errors name the destination, not the temporary
    const std::string real = tmp;
    try {
      fill(f);
      f.close();
    } catch (...) {
      f.path_ = real;
      throw;
    }
  });
}

std::string H5File::where(const std::string& p) const { return str(path_, ": '", norm(p), "'"); }

bool H5File::has(const std::string& p) const {
  SMPLCAP_CHECK(id_ >= 0, IoError, path_, ": file is closed");
  std::string n = norm(p);
  if (n == "/") return true;
  size_t pos = 1;
  while (true) {
    size_t slash = n.find('/', pos);
    std::string prefix = n.substr(0, slash);
    if (H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) break;
    pos = slash + 1;
  }
  return H5Oexists_by_name(id_, n.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> H5File::keys(const std::string& group) const {
  SMPLCAP_CHECK(has(group), FormatError, where(group), ": no such group");
  Hid g(H5Gopen2(id_, norm(group).c_str(), H5P_DEFAULT), H5Gclose);
  SMPLCAP_CHECK(g.ok(), FormatError, where(group), ": not a group");
  std::vector<std::string> out;
  hsize_t idx = 0;
  H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &out);
  std::sort(out.begin(), out.end());
  return out;
}

bool H5File::is_group(const std::string& p) const {
  SMPLCAP_CHECK(has(p), FormatError, where(p), ": no such group or dataset");
  Hid o(H5Oopen(id_, norm(p).c_str(), H5P_DEFAULT), H5Oclose);
  SMPLCAP_CHECK(o.ok(), FormatError, where(p), ": cannot open");
  return H5Iget_type(o.get()) == H5I_GROUP;
}

namespace {
Hid open_dataset(hid_t file, const std::string& p, const std::string& where, bool exists) {
  SMPLCAP_CHECK(exists, FormatError, where, ": no such dataset");
  Hid d(H5Dopen2(file, norm(p).c_str(), H5P_DEFAULT), H5Dclose);
  SMPLCAP_CHECK(d.ok(), FormatError, where, ": not a dataset");
  return d;
}
}  // namespace

bool H5File::is_string(const std::string& p) const {
  Hid d = open_dataset(id_, p, where(p), has(p));
  Hid t(H5Dget_type(d.get()), H5Tclose);
  return H5Tget_class(t.get()) == H5T_STRING;
}

std::vector<int64_t> H5File::shape(const std::string& p) const {
  Hid d = open_dataset(id_, p, where(p), has(p));
  Hid s(H5Dget_space(d.get()), H5Sclose);
  return space_dims(s.get());
}

at::Tensor H5File::read(const std::string& p) const {
  const std::string w = where(p);
  Hid d = open_dataset(id_, p, w, has(p));
  Hid t(H5Dget_type(d.get()), H5Tclose);
  Hid s(H5Dget_space(d.get()), H5Sclose);
  const H5T_class_t cls = H5Tget_class(t.get());
  const size_t size = H5Tget_size(t.get());
  c10::ScalarType st;
  hid_t mem;
  if (cls == H5T_FLOAT) {
    st = size <= 4 ? at::kFloat : at::kDouble;
    mem = size <= 4 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
  } else if (cls == H5T_INTEGER || cls == H5T_ENUM) {
    // h5py stores numpy bools as an enum over int8.
    hid_t base = cls == H5T_ENUM ? H5Tget_super(t.get()) : H5Tcopy(t.get());
    Hid b(base, H5Tclose);
    const bool is_signed = H5Tget_sign(b.get()) == H5T_SGN_2;
    const size_t bs = H5Tget_size(b.get());
    if (bs == 1) {
      st = is_signed ? at::kChar : at::kByte;
      mem = is_signed ? H5T_NATIVE_INT8 : H5T_NATIVE_UINT8;
    } else if (bs == 2) {
      st = is_signed ? at::kShort : at::kInt;
      mem = is_signed ? H5T_NATIVE_INT16 : H5T_NATIVE_INT32;
    } else if (bs == 4) {
      st = is_signed ? at::kInt : at::kLong;
      mem = is_signed ? H5T_NATIVE_INT32 : H5T_NATIVE_INT64;
    } else {
      st = at::kLong;
      mem = is_signed ? H5T_NATIVE_INT64 : H5T_NATIVE_UINT64;  // uint64 kept bitwise in int64
    }
  } else {
    throw FormatError(str(w, ": not a numeric dataset (HDF5 type class ", static_cast<int>(cls), ")"));
  }
  uint64_t numel = 0;
  std::vector<int64_t> dims = checked_dims(s.get(), numel, w);
  check_storage(d.get(), numel, c10::elementSize(st), w);
  at::Tensor out;
  try {
    out = at::empty(dims, at::TensorOptions().dtype(st));
  } catch (const c10::Error&) {
    throw FormatError(str(w, ": dataset too large to read"));
  }
  if (out.numel() == 0) return out;
  SMPLCAP_CHECK(H5Dread(d.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data_ptr()) >= 0, FormatError, w,
                ": cannot read the data (corrupt file?)");
  return out;
}

std::vector<std::string> H5File::read_strings(const std::string& p) const {
  const std::string w = where(p);
  Hid d = open_dataset(id_, p, w, has(p));
  Hid t(H5Dget_type(d.get()), H5Tclose);
  Hid s(H5Dget_space(d.get()), H5Sclose);
  const H5T_class_t cls = H5Tget_class(t.get());
  if (cls == H5T_FLOAT || cls == H5T_INTEGER) {
    // pose-hg-train's convert_annot.py stores names as [N, L] arrays of character codes, 0-padded.
    at::Tensor codes = read(p).to(at::kDouble);
    SMPLCAP_CHECK(codes.dim() == 1 || codes.dim() == 2, FormatError, w,
                  ": numeric dataset read as strings must be [N, L] character codes, has ", codes.sizes());
    if (codes.dim() == 1) codes = codes.unsqueeze(0);
    codes = codes.contiguous();
    SMPLCAP_CHECK(codes.numel() == 0 || ((codes == codes.round()).all().item<bool>() && codes.min().item<double>() >= 0 &&
                                         codes.max().item<double>() <= 255),
                  FormatError, w, ": holds numbers, not strings or character codes (integers 0..255)");
    const double* c = codes.data_ptr<double>();
    std::vector<std::string> out;
    for (int64_t i = 0; i < codes.size(0); ++i) {
      std::string str_i;
      for (int64_t j = 0; j < codes.size(1) && c[i * codes.size(1) + j] > 0; ++j)
        str_i.push_back(static_cast<char>(c[i * codes.size(1) + j]));
      out.push_back(std::move(str_i));
    }
    return out;
  }
  SMPLCAP_CHECK(cls == H5T_STRING, FormatError, w, ": holds neither strings nor character codes");
  hssize_t n = H5Sget_simple_extent_npoints(s.get());
  SMPLCAP_CHECK(n >= 0, FormatError, w, ": bad dataspace");
  if (n == 0) return {};
  check_storage(d.get(), static_cast<uint64_t>(n),
                H5Tis_variable_str(t.get()) > 0 ? sizeof(char*) : std::max<size_t>(1, H5Tget_size(t.get())), w);
  hid_t did = d.get(), sid = s.get();
  return read_string_data(
      t.get(), static_cast<size_t>(n),
      [did](hid_t mt, void* buf) { return H5Dread(did, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); }, sid, w);
}

namespace {
Hid make_lcpl() {
  Hid l(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(l.get(), 1);
  H5Pset_char_encoding(l.get(), H5T_CSET_UTF8);
  return l;
}
}  // namespace

void H5File::write(const std::string& p, const at::Tensor& tensor, int gzip) {
  const std::string w = where(p);
  SMPLCAP_CHECK(id_ >= 0 && writable_, IoError, path_, ": not open for writing");
  SMPLCAP_CHECK(tensor.defined(), ConfigError, w, ": undefined tensor");
  at::Tensor t = tensor.detach().to(at::kCPU);
  if (t.scalar_type() == at::kHalf || t.scalar_type() == at::kBFloat16) t = t.to(at::kFloat);
  if (t.scalar_type() == at::kBool) t = t.to(at::kByte);
  t = t.contiguous();
  hid_t mem = native_type_for(t.scalar_type());
  SMPLCAP_CHECK(mem >= 0, ConfigError, w, ": dtype ", t.scalar_type(), " cannot be written to HDF5");
  std::string n = norm(p);
  if (has(n)) H5Ldelete(id_, n.c_str(), H5P_DEFAULT);
  std::vector<hsize_t> dims(t.sizes().begin(), t.sizes().end());
  Hid space(dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
            H5Sclose);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (gzip > 0 && !dims.empty() && t.numel() > 0) {
    // Chunks of about 1 MiB along the first axis.
    std::vector<hsize_t> chunk = dims;
    const hsize_t row = static_cast<hsize_t>(t.numel() / std::max<int64_t>(1, t.size(0))) * t.element_size();
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], (1u << 20) / std::max<hsize_t>(1, row)));
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(dcpl.get(), static_cast<unsigned>(std::min(gzip, 9)));
  }
  Hid lcpl = make_lcpl();
  Hid d(H5Dcreate2(id_, n.c_str(), mem, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT), H5Dclose);
  SMPLCAP_CHECK(d.ok(), IoError, w, ": cannot create the dataset");
  if (t.numel() > 0)
    SMPLCAP_CHECK(H5Dwrite(d.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data_ptr()) >= 0, IoError, w,
                  ": write failed (disk full?)");
}

void H5File::write_strings(const std::string& p, const std::vector<std::string>& strings, std::vector<int64_t> shape,
                           size_t fixed_length) {
  const std::string w = where(p);
  SMPLCAP_CHECK(id_ >= 0 && writable_, IoError, path_, ": not open for writing");
  if (shape.empty()) shape = {static_cast<int64_t>(strings.size())};
  int64_t total = 1;
  for (int64_t s : shape) total *= s;
  SMPLCAP_CHECK(total == static_cast<int64_t>(strings.size()), ConfigError, w, ": ", strings.size(),
                " strings do not fill the shape");
  std::string n = norm(p);
  if (has(n)) H5Ldelete(id_, n.c_str(), H5P_DEFAULT);
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (fixed_length > 0) {
    // Fixed-length, null-padded (as h5py writes numpy 'S' arrays and pose-hg-train's files have).
    size_t len = fixed_length;
    for (const auto& x : strings) len = std::max(len, x.size());
    std::vector<char> buf(strings.size() * len, '\0');
    for (size_t i = 0; i < strings.size(); ++i) std::copy(strings[i].begin(), strings[i].end(), buf.begin() + long(i * len));
    H5Tset_size(type.get(), len);
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    Hid lcpl = make_lcpl();
    Hid d(H5Dcreate2(id_, n.c_str(), type.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
    SMPLCAP_CHECK(d.ok(), IoError, w, ": cannot create the dataset");
    if (!buf.empty())
      SMPLCAP_CHECK(H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0, IoError, w,
                    ": write failed (disk full?)");
    return;
  }
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Hid lcpl = make_lcpl();
  Hid d(H5Dcreate2(id_, n.c_str(), type.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  SMPLCAP_CHECK(d.ok(), IoError, w, ": cannot create the dataset");
  std::vector<const char*> ptrs;
  for (const auto& s : strings) ptrs.push_back(s.c_str());
  if (!ptrs.empty())
    SMPLCAP_CHECK(H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) >= 0, IoError, w,
                  ": write failed (disk full?)");
}

std::vector<std::string> H5File::attribute_names(const std::string& p) const {
  SMPLCAP_CHECK(has(p), FormatError, where(p), ": no such group or dataset");
  Hid o(H5Oopen(id_, norm(p).c_str(), H5P_DEFAULT), H5Oclose);
  std::vector<std::string> out;
  hsize_t idx = 0;
  H5Aiterate2(o.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr, &out);
  return out;
}

bool H5File::has_attribute(const std::string& p, const std::string& name) const {
  if (!has(p)) return false;
  return H5Aexists_by_name(id_, norm(p).c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

H5Attribute H5File::read_attribute(const std::string& p, const std::string& name) const {
  const std::string w = str(where(p), " attribute '", name, "'");
  SMPLCAP_CHECK(has_attribute(p, name), FormatError, w, ": no such attribute");
  Hid a(H5Aopen_by_name(id_, norm(p).c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  SMPLCAP_CHECK(a.ok(), FormatError, w, ": cannot open");
  Hid t(H5Aget_type(a.get()), H5Tclose);
  Hid s(H5Aget_space(a.get()), H5Sclose);
  hssize_t n = H5Sget_simple_extent_npoints(s.get());
  SMPLCAP_CHECK(n >= 0, FormatError, w, ": bad dataspace");
  const H5T_class_t cls = H5Tget_class(t.get());
  hid_t aid = a.get();
  if (cls == H5T_STRING) {
    SMPLCAP_CHECK(n >= 1, FormatError, w, ": empty string attribute");
    auto v = read_string_data(t.get(), static_cast<size_t>(n), [aid](hid_t mt, void* buf) { return H5Aread(aid, mt, buf); },
                              s.get(), w);
    return v.front();
  }
  if (cls == H5T_INTEGER || cls == H5T_ENUM) {
    std::vector<int64_t> v(static_cast<size_t>(n));
    SMPLCAP_CHECK(n == 0 || H5Aread(aid, H5T_NATIVE_INT64, v.data()) >= 0, FormatError, w, ": cannot read");
    if (n == 1 && H5Sget_simple_extent_ndims(s.get()) == 0) return v.front();
    return v;
  }
  if (cls == H5T_FLOAT) {
    std::vector<double> v(static_cast<size_t>(n));
    SMPLCAP_CHECK(n == 0 || H5Aread(aid, H5T_NATIVE_DOUBLE, v.data()) >= 0, FormatError, w, ": cannot read");
    if (n == 1 && H5Sget_simple_extent_ndims(s.get()) == 0) return v.front();
    return v;
  }
  throw FormatError(str(w, ": unsupported attribute type"));
}

void H5File::write_attribute(const std::string& p, const std::string& name, const H5Attribute& value) {
  const std::string w = str(where(p), " attribute '", name, "'");
  SMPLCAP_CHECK(id_ >= 0 && writable_, IoError, path_, ": not open for writing");
  SMPLCAP_CHECK(has(p), FormatError, where(p), ": no such group or dataset");
  const std::string n = norm(p);
  if (H5Aexists_by_name(id_, n.c_str(), name.c_str(), H5P_DEFAULT) > 0)
    H5Adelete_by_name(id_, n.c_str(), name.c_str(), H5P_DEFAULT);
  auto create = [&](hid_t type, hid_t space) {
    Hid a(H5Acreate_by_name(id_, n.c_str(), name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
          H5Aclose);
    SMPLCAP_CHECK(a.ok(), IoError, w, ": cannot create");
    return a;
  };
  herr_t rc = 0;
  if (const auto* s = std::get_if<std::string>(&value)) {
    Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid a = create(type.get(), space.get());
    const char* ptr = s->c_str();
    rc = H5Awrite(a.get(), type.get(), &ptr);
  } else if (const auto* i = std::get_if<int64_t>(&value)) {
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid a = create(H5T_NATIVE_INT64, space.get());
    rc = H5Awrite(a.get(), H5T_NATIVE_INT64, i);
  } else if (const auto* f = std::get_if<double>(&value)) {
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid a = create(H5T_NATIVE_DOUBLE, space.get());
    rc = H5Awrite(a.get(), H5T_NATIVE_DOUBLE, f);
  } else if (const auto* vd = std::get_if<std::vector<double>>(&value)) {
    hsize_t dim = vd->size();
    Hid space(H5Screate_simple(1, &dim, nullptr), H5Sclose);
    Hid a = create(H5T_NATIVE_DOUBLE, space.get());
    if (dim) rc = H5Awrite(a.get(), H5T_NATIVE_DOUBLE, vd->data());
  } else if (const auto* vi = std::get_if<std::vector<int64_t>>(&value)) {
    hsize_t dim = vi->size();
    Hid space(H5Screate_simple(1, &dim, nullptr), H5Sclose);
    Hid a = create(H5T_NATIVE_INT64, space.get());
    if (dim) rc = H5Awrite(a.get(), H5T_NATIVE_INT64, vi->data());
  }
  SMPLCAP_CHECK(rc >= 0, IoError, w, ": write failed");
}

}  // namespace smplcap::io
