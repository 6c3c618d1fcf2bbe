// SPDX-License-Identifier: BSD-3-Clause
// MATLAB .mat files through libmatio (the only unit that includes matio.h).
#include "smplcap/io/mat.h"

#include <matio.h>
#include <torch/types.h>

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "io_detail.h"

namespace smplcap::io {

namespace {

const matvar_t* mv(const void* p) { return static_cast<const matvar_t*>(p); }

bool numeric_class(matio_classes c) {
  switch (c) {
    case MAT_C_DOUBLE: case MAT_C_SINGLE: case MAT_C_INT8: case MAT_C_UINT8: case MAT_C_INT16:
    case MAT_C_UINT16: case MAT_C_INT32: case MAT_C_UINT32: case MAT_C_INT64: case MAT_C_UINT64:
      return true;
    default:
      return false;
  }
}

// Bytes per element of a numeric class as element() reads it (0 for other classes).
size_t class_element_size(matio_classes c) {
  switch (c) {
    case MAT_C_DOUBLE: case MAT_C_INT64: case MAT_C_UINT64: return 8;
    case MAT_C_SINGLE: case MAT_C_INT32: case MAT_C_UINT32: return 4;
    case MAT_C_INT16: case MAT_C_UINT16: return 2;
    case MAT_C_INT8: case MAT_C_UINT8: return 1;
    default: return 0;
  }
}

// Element i of a numeric matvar as a double (the class says how the data is stored).
double element(const matvar_t* v, size_t i) {
  const void* d = v->data;
  switch (v->class_type) {
    case MAT_C_DOUBLE: return static_cast<const double*>(d)[i];
    case MAT_C_SINGLE: return static_cast<const float*>(d)[i];
    case MAT_C_INT8: return static_cast<const int8_t*>(d)[i];
    case MAT_C_UINT8: return static_cast<const uint8_t*>(d)[i];
    case MAT_C_INT16: return static_cast<const int16_t*>(d)[i];
    case MAT_C_UINT16: return static_cast<const uint16_t*>(d)[i];
    case MAT_C_INT32: return static_cast<const int32_t*>(d)[i];
    case MAT_C_UINT32: return static_cast<const uint32_t*>(d)[i];
    case MAT_C_INT64: return static_cast<double>(static_cast<const int64_t*>(d)[i]);
    case MAT_C_UINT64: return static_cast<double>(static_cast<const uint64_t*>(d)[i]);
    default: return NAN;
  }
}

// The declared dimensions of a variable (and of its struct fields and cells) against the file's
// bytes, from the header alone, before Mat_VarRead allocates what they say: every element takes at
// least one byte of the file, or of its zlib stream (1032 bytes of data per compressed byte at most).
void check_declared(matvar_t* v, uint64_t budget, const std::string& where, int depth) {
  if (!v) return;
  SMPLCAP_CHECK(depth < 64, FormatError, where, ": structs or cells nested more than 64 levels deep");
  uint64_t n = 1;
  for (int i = 0; i < v->rank; ++i)
    SMPLCAP_CHECK(!__builtin_mul_overflow(n, static_cast<uint64_t>(v->dims[i]), &n), FormatError, where,
                  ": dimensions too large");
  SMPLCAP_CHECK(n <= budget, FormatError, where, ": declares ", n, " elements, more than the file's data can hold (",
                budget, " at most; corrupt file?)");
  if (v->class_type == MAT_C_STRUCT) {
    const unsigned nf = Mat_VarGetNumberOfFields(v);
    for (uint64_t i = 0; i < n; ++i)
      for (unsigned f = 0; f < nf; ++f) check_declared(Mat_VarGetStructFieldByIndex(v, f, i), budget, where, depth + 1);
  } else if (v->class_type == MAT_C_CELL && v->data) {
    for (uint64_t i = 0; i < n && i <= INT32_MAX; ++i) check_declared(Mat_VarGetCell(v, static_cast<int>(i)), budget, where, depth + 1);
  }
}

// A MAT 5 file (the 128-byte header, then one data element per variable, each with an 8-byte tag
// giving its type and byte count) whose last element ends past the end of the file: it was cut
// short. libmatio reads a cut compressed variable without an error, as zeros, so the elements'
// declared sizes are checked against the file's size here. MAT 4 and 7.3 (HDF5) files are left to
// their readers.
void check_mat5_not_truncated(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // open_mat reports it
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end < 128) return;
  unsigned char header[128];
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(header), sizeof(header))) return;
  const bool little = header[126] == 'I' && header[127] == 'M';  // written "IM" by a little-endian host
  const bool big = header[126] == 'M' && header[127] == 'I';
  if (!little && !big) return;
  auto u16 = [&](const unsigned char* b) { return little ? b[0] | (b[1] << 8) : (b[0] << 8) | b[1]; };
  if (u16(header + 124) != 0x0100) return;  // 0x0200: MAT 7.3 (HDF5)
  auto u32 = [&](const unsigned char* b) {
    return little ? uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24
                  : uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24;
  };
  std::streamoff pos = 128;
  // Fewer than 8 bytes left is not an element (padding); matio stops there too.
  while (end - pos >= 8) {
    unsigned char tag[8];
    in.seekg(pos);
    if (!in.read(reinterpret_cast<char*>(tag), sizeof(tag))) return;
    const uint32_t type = u32(tag);
    if (type != 14 && type != 15) return;  // not miMATRIX or miCOMPRESSED: left to matio
    const std::streamoff bytes = u32(tag + 4);
    SMPLCAP_CHECK(bytes <= end - pos - 8, FormatError, path, ": truncated MAT file: the ",
                  type == 15 ? "compressed " : "", "variable at byte ", pos, " declares ", bytes,
                  " bytes of data, but the file ends ", end - pos - 8, " bytes after its tag (",
                  end, " bytes in all; cut short?)");
    pos += 8 + bytes;
  }
}

mat_t* open_mat(const std::string& path) {
  std::error_code ec;
  SMPLCAP_CHECK(std::filesystem::is_regular_file(path, ec), IoError, path, ": no such file");
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  // The file exists and is a regular file: matio refusing it means its content.
  SMPLCAP_CHECK(mat, FormatError, path, ": not a MAT file (expected a MATLAB 5 or 7.3 .mat; the file has ",
                std::filesystem::file_size(path, ec), " bytes)");
  return mat;
}

}  // namespace

bool MatValue::is_numeric() const { return var_ && numeric_class(mv(var_)->class_type); }
bool MatValue::is_char() const { return var_ && mv(var_)->class_type == MAT_C_CHAR; }
bool MatValue::is_struct() const { return var_ && mv(var_)->class_type == MAT_C_STRUCT; }
bool MatValue::is_cell() const { return var_ && mv(var_)->class_type == MAT_C_CELL; }

std::vector<int64_t> MatValue::dims() const {
  if (!var_) return {};
  const matvar_t* v = mv(var_);
  std::vector<int64_t> d;
  for (int i = 0; i < v->rank; ++i) d.push_back(static_cast<int64_t>(v->dims[i]));
  return d;
}

int64_t MatValue::numel() const {
  if (!var_) return 0;
  return detail::checked_numel(dims(), 8, where_);  // 8: the widest item a MAT array converts to
}

at::Tensor MatValue::array() const {
  SMPLCAP_CHECK(is_numeric(), FormatError, where_, ": expected a numeric array",
                var_ ? "" : " (missing)");
  const matvar_t* v = mv(var_);
  std::vector<int64_t> shape = dims();
  std::reverse(shape.begin(), shape.end());
  // The declared dimensions against the bytes matio read, before allocating (element() reads
  // elements of the class's size, whatever data_size says).
  const int64_t n = numel();
  const size_t item = class_element_size(v->class_type);
  SMPLCAP_CHECK(n == 0 || (v->data && static_cast<uint64_t>(n) <= v->nbytes / item), FormatError, where_,
                ": array data is missing or truncated (", v->nbytes, " bytes for ", n, " elements of ", item, " bytes)");
  at::Tensor t = torch::empty(shape, torch::kDouble);
  double* out = t.data_ptr<double>();
  // MATLAB's column-major order read as row-major with the dimensions reversed: no permutation.
  for (int64_t i = 0; i < n; ++i) out[i] = element(v, static_cast<size_t>(i));
  return t;
}

double MatValue::scalar(double fallback) const {
  if (!var_) return fallback;
  const matvar_t* v = mv(var_);
  if (!v->data || v->nbytes == 0) return fallback;
  if (v->class_type == MAT_C_CHAR) {
    if (v->data_size != 1 && (v->data_size != 2 || v->nbytes < 2)) return fallback;
    const int c = v->data_size == 1 ? static_cast<const char*>(v->data)[0] : static_cast<const uint16_t*>(v->data)[0];
    return c >= '0' && c <= '9' ? c - '0' : fallback;
  }
  if (!numeric_class(v->class_type) || v->nbytes < class_element_size(v->class_type)) return fallback;
  return element(v, 0);
}

std::string MatValue::string() const {
  if (!is_char()) return "";
  const matvar_t* v = mv(var_);
  if (!v->data) return "";
  // Characters are read as 1 or 2 bytes each: any other element size (a corrupt file) is refused
  // rather than read past the data.
  SMPLCAP_CHECK(v->data_size == 1 || v->data_size == 2, FormatError, where_, ": character data of ",
                v->data_size, "-byte elements (expected 1 or 2)");
  const size_t n = v->nbytes / v->data_size;
  std::string s;
  for (size_t i = 0; i < n; ++i)
    s.push_back(v->data_size == 1 ? static_cast<const char*>(v->data)[i]
                                  : static_cast<char>(static_cast<const uint16_t*>(v->data)[i]));
  return s;
}

MatValue MatValue::field(const std::string& name, int64_t index) const {
  if (!is_struct() || index < 0 || index >= numel()) return {};
  matvar_t* f = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(mv(var_)), name.c_str(), static_cast<size_t>(index));
  if (!f) return {};
  return MatValue(f, str(where_, ".", name, index > 0 ? str("(", index + 1, ")") : std::string()));
}

MatValue MatValue::cell(int64_t index) const {
  if (!is_cell() || index < 0 || index >= numel() || index > INT32_MAX) return {};
  matvar_t* c = Mat_VarGetCell(const_cast<matvar_t*>(mv(var_)), static_cast<int>(index));
  if (!c) return {};
  return MatValue(c, str(where_, "{", index + 1, "}"));
}

MatValue MatVariable::value() const {
  return var_ ? MatValue(var_.get(), str(file_, ": '", name_, "'")) : MatValue();
}

std::vector<std::string> mat_variable_names(const std::string& path) {
  mat_t* mat = open_mat(path);
  std::vector<std::string> names;
  matvar_t* v;
  while ((v = Mat_VarReadNextInfo(mat)) != nullptr) {
    if (v->name) names.emplace_back(v->name);
    Mat_VarFree(v);
  }
  Mat_Close(mat);
  return names;
}

MatVariable read_mat_variable(const std::string& path, const std::string& name) {
  mat_t* mat = open_mat(path);
  try {
    check_mat5_not_truncated(path);
  } catch (...) {
    Mat_Close(mat);
    throw;
  }
  if (matvar_t* info = Mat_VarReadInfo(mat, name.c_str())) {
    std::error_code ec;
    const uint64_t bytes = std::filesystem::file_size(path, ec);
    const uint64_t budget = ec ? ~uint64_t(0) : info->compression == MAT_COMPRESSION_ZLIB ? bytes * 1032 : bytes;
    try {
      check_declared(info, budget, str(path, ": '", name, "'"), 0);
    } catch (...) {
      Mat_VarFree(info);
      Mat_Close(mat);
      throw;
    }
    Mat_VarFree(info);
  }
  matvar_t* v = Mat_VarRead(mat, name.c_str());
  Mat_Close(mat);
  if (!v) {
    std::string present;
    for (const auto& n : mat_variable_names(path)) present += (present.empty() ? "'" : ", '") + n + "'";
    throw FormatError(str(path, ": no variable '", name, "' (",
                          present.empty() ? std::string("the file holds no readable variable: empty, or cut short?")
                                          : "the file holds " + present,
                          ")"));
  }
  MatVariable out;
  out.var_ = std::shared_ptr<void>(v, [](void* p) { Mat_VarFree(static_cast<matvar_t*>(p)); });
  out.file_ = path;
  out.name_ = name;
  return out;
}

void write_mat_array(const std::string& path, const std::string& name, const at::Tensor& array) {
  SMPLCAP_CHECK(array.defined() && array.dim() >= 1, ConfigError, path, ": '", name, "' must be a defined array");
  // Row-major with reversed dimensions is MATLAB's column-major layout of the original dims.
  at::Tensor d = array.detach().to(torch::kCPU, torch::kDouble).contiguous();
  std::vector<size_t> dims(d.sizes().rbegin(), d.sizes().rend());
  if (dims.size() == 1) dims.push_back(1);
  write_atomically(path, [&](const std::string& tmp) {
    mat_t* mat = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
    SMPLCAP_CHECK(mat, IoError, tmp, ": cannot create a MAT file");
    matvar_t* var = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, static_cast<int>(dims.size()), dims.data(),
                                  d.data_ptr<double>(), MAT_F_DONT_COPY_DATA);
    const int rc = var ? Mat_VarWrite(mat, var, MAT_COMPRESSION_ZLIB) : 1;
    if (var) Mat_VarFree(var);
    Mat_Close(mat);
    SMPLCAP_CHECK(rc == 0, IoError, path, ": cannot write '", name, "'");
  });
}

}  // namespace smplcap::io
