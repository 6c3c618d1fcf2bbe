// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// SMPL model data Φ = [T̄, W, S, J, P] (SPEC.md §1) as the file holds it, before any dtype/device
/// conversion. Sizes come from the file (N vertices, J joints, S shape directions), never constants.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace smplcap::body {

/// Raw model arrays, all dense CPU tensors (float64 for reals, int64 for indices).
struct ModelData {
  at::Tensor v_template;          ///< [N, 3] rest-pose template T̄ (metres)
  at::Tensor shapedirs;           ///< [N, 3, S] shape blend directions
  at::Tensor posedirs;            ///< [N, 3, 9*(J-1)] pose blend directions
  at::Tensor J_regressor;         ///< [J, N] joint regressor (dense here, sparse in .pkl files)
  at::Tensor weights;             ///< [N, J] linear-blend-skinning weights
  at::Tensor kintree_table;       ///< [2, J] int64; row 0 = parents (root = -1), row 1 = ids
  at::Tensor faces;               ///< [F, 3] int64 triangle indices (file key `f`)
  at::Tensor cocoplus_regressor;  ///< [19, N] LSP-14 + 5 face keypoint regressor; undefined if absent
  std::string source;             ///< the file it came from (for error messages), "" if built in memory

  int64_t num_vertices() const { return v_template.size(0); }
  int64_t num_joints() const { return weights.size(1); }
  int64_t num_betas() const { return shapedirs.size(2); }
  bool has_cocoplus_regressor() const { return cocoplus_regressor.defined(); }
  /// Parents as a vector (parents[0] == -1).
  std::vector<int64_t> parents() const;

  /// Checks every shape against the others and for finite values; throws FormatError naming
  /// `source` and the offending key.
  void validate() const;
};

/// Reads a model file: `.pkl` (official SMPL pickle, restricted unpickler), `.npz` (as smplx
/// reads it) or `.h5`/`.hdf5` (this library's layout, same dataset names). Throws IoError for a
/// missing/unreadable file and FormatError (naming file and key) for bad content.
ModelData load_model_data(const std::string& path);

/// Writes a model file, format by extension (.pkl written with the official structure: chumpy
/// `Ch` wrappers and a scipy `csc_matrix` J_regressor). Atomic: no half file on error.
void save_model_data(const ModelData& model, const std::string& path);

/// `smplcap convert-model`: load `src` (any supported format) and save it as `dst`.
void convert_model(const std::string& src, const std::string& dst);

}  // namespace smplcap::body
