// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// MATLAB .mat files (v5 and v7.3 as libmatio reads them): the one place smplcap calls matio. The
/// dataset readers (LSP `joints.mat`, the MPII release struct, MPI-INF-3DHP `annot.mat`, format
/// detection) navigate variables through MatValue; matio's types stay out of this header.
///
/// Example:
/// \code
///   smplcap::io::MatVariable joints = smplcap::io::read_mat_variable("joints.mat", "joints");
///   at::Tensor a = joints.value().array();  // float64, MATLAB dims reversed: [N, 14, 3] for 3x14xN
///   smplcap::io::MatVariable rel = smplcap::io::read_mat_variable("mpii.mat", "RELEASE");
///   std::string name = rel.value().field("annolist").field("image", 0).field("name").string();
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace smplcap::io {

/// A node of a variable read from a MAT file: numeric array, char array, struct array or cell
/// array. A view: valid while the MatVariable it came from lives. A missing field or cell gives a
/// null MatValue (valid() false), so optional parts can be probed without checks at every step.
class MatValue {
 public:
  MatValue() = default;
  /// False for a missing field/cell/variable.
  bool valid() const { return var_ != nullptr; }
  bool is_numeric() const;  ///< double, single or an integer class (logical included)
  bool is_char() const;
  bool is_struct() const;
  bool is_cell() const;
  /// MATLAB dimensions (column-major order; at least 2). Empty for a null value.
  std::vector<int64_t> dims() const;
  /// Number of elements (struct array: number of structs). 0 for a null value.
  int64_t numel() const;

  /// A numeric array as a float64 tensor with MATLAB's dimensions reversed, so that element
  /// (i0, i1, ..., ik) of the MATLAB array is t[ik]...[i1][i0] (a 3x14xN array gives [N, 14, 3]).
  /// FormatError naming the file and this value's path when it is not numeric.
  at::Tensor array() const;
  /// Element 0 as a number; `fallback` for a null or empty value or an unsupported class. A char
  /// value gives its first digit ('1' → 1: the MPII release writes some flags as text).
  double scalar(double fallback = NAN) const;
  /// A char array as a string; "" for a null or non-char value.
  std::string string() const;
  /// Field `name` of struct element `index`; null when this is not a struct or has no such field.
  MatValue field(const std::string& name, int64_t index = 0) const;
  /// Cell `index` (linear, column-major); null when this is not a cell array or out of range.
  MatValue cell(int64_t index) const;
  /// "file:var.field(3).sub" for messages.
  const std::string& where() const { return where_; }

 private:
  friend class MatVariable;
  MatValue(const void* var, std::string where) : var_(var), where_(std::move(where)) {}
  const void* var_ = nullptr;  // matvar_t
  std::string where_;
};

/// A variable read from a MAT file; owns the data its MatValues point into. Movable.
class MatVariable {
 public:
  MatVariable() = default;
  /// The variable's root value.
  MatValue value() const;
  const std::string& name() const { return name_; }

 private:
  friend MatVariable read_mat_variable(const std::string&, const std::string&);
  std::shared_ptr<void> var_;  // matvar_t, freed with Mat_VarFree
  std::string file_, name_;
};

/// Names of the variables in `path` (without reading their data). IoError when the file cannot be
/// opened as a MAT file.
std::vector<std::string> mat_variable_names(const std::string& path);
/// Reads variable `name` of `path`. IoError when the file cannot be opened, FormatError naming the
/// file and variable when it has no such variable.
MatVariable read_mat_variable(const std::string& path, const std::string& name);
/// Writes a MAT v5 file (zlib-compressed) holding one float64 array `name`: `array` given with
/// MATLAB's dimensions reversed (as array() returns it; [N, 14, 3] writes a 3x14xN array).
/// Atomic: a temporary file renamed onto `path`.
void write_mat_array(const std::string& path, const std::string& name, const at::Tensor& array);

}  // namespace smplcap::io
