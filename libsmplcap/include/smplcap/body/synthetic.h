// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// A deterministic, licence-free stand-in for the SMPL model file: same sizes (6890 vertices,
/// 13776 faces, 24 joints, 207 pose directions), SMPL's joint tree and coordinate frame, human
/// proportions, and blend shapes / regressors that behave like SMPL's. It carries no SMPL data.
/// Tests, demos and benchmarks use it where the licensed model is not available. The design is
/// described in docs/synthetic_model.md.
///
/// Example:
/// \code
///   smplcap::body::SyntheticModelOptions opts;
///   opts.num_betas = 10;
///   smplcap::body::ModelData model = smplcap::body::make_synthetic_model(opts);
///   model.validate();
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <string>
#include <vector>

#include "smplcap/body/model_data.h"
#include "smplcap/body/smpl.h"

namespace smplcap::body {

/// Options of make_synthetic_model().
struct SyntheticModelOptions {
  /// Number of shape directions S in `shapedirs` [N, 3, S], 0..300 (SMPL 1.1 files have 300).
  /// Directions 0..9 are designed (0 = stature, see docs); 10.. are smooth random fields.
  TORCH_ARG(int64_t, num_betas) = 10;
  /// Seeds the random shape directions 10.. (the template, weights, regressors and directions
  /// 0..9 do not depend on it). Same seed, same bytes.
  TORCH_ARG(uint64_t, seed) = 0;
  /// Rest-pose stature with betas = 0 (max − min of v_template's y), metres. The whole model
  /// (template, blend shapes) is scaled about the origin to reach it.
  TORCH_ARG(double, height_m) = 1.70;
};

/// Builds the synthetic model: float64 CPU tensors, `source` = "<synthetic>".
///   v_template [6890, 3], shapedirs [6890, 3, num_betas], posedirs [6890, 3, 207],
///   J_regressor [24, 6890], weights [6890, 24], kintree_table [2, 24] (SMPL's parents),
///   faces [13776, 3] int64 (one closed, consistently outward-oriented surface),
///   cocoplus_regressor [19, 6890] (LSP-14 + nose, eyes, ears).
/// Throws ConfigError for num_betas outside [0, 300] or a non-positive / non-finite height_m.
ModelData make_synthetic_model(const SyntheticModelOptions& opts = {});

/// Writes the synthetic model: `out` with a model extension (.h5, .hdf5, .npz, .pkl) → that file;
/// anything else is a folder that gets synthetic_smpl.{h5,npz,pkl}. Returns the paths written
/// (each atomically).
std::vector<std::string> write_synthetic_model(const std::string& out, const SyntheticModelOptions& opts = {});

/// True for the names that mean the synthetic model: "synthetic" and "<synthetic>" (its `source`).
bool is_synthetic_model_name(const std::string& name);

/// The body model a user names: the synthetic model for is_synthetic_model_name(), else the model
/// file at `path_or_synthetic` (.pkl, .npz, .h5; see SMPL's constructor).
SMPL load_body_model(const std::string& path_or_synthetic, int64_t num_betas = 10, c10::ScalarType dtype = c10::kFloat,
                     c10::Device device = c10::kCPU);

/// The file `make-synthetic-data` (data::make_synthetic_data) writes into every folder it fills:
/// JSON naming the generator. Training records "synthetic renders only" when every image set lies
/// in such a folder, and capture skips its warning about such a checkpoint on a marked video.
inline constexpr const char* kSyntheticDataMarker = "smplcap_synthetic.json";
/// True when `path` (a file or folder) is synthetic data: the marker is in `path` itself (a folder)
/// or in one of its three enclosing folders.
bool is_synthetic_data(const std::string& path);

/// The designed rest joint centres [24, 3] (float64) for these options; equal to
/// `J_regressor · v_template` of make_synthetic_model(opts) up to rounding.
at::Tensor synthetic_rest_joints(const SyntheticModelOptions& opts = {});

/// One body part of the synthetic mesh: a closed tube with rounded ends. Its vertices and faces
/// are contiguous; the faces that join the parts into one surface come after all parts.
struct SyntheticPart {
  std::string name;       ///< e.g. "torso", "left_arm"
  int64_t first_vertex;   ///< first row of v_template
  int64_t num_vertices;   ///< rings × segments + 2 poles
  int64_t first_face;     ///< first row of faces
  int64_t num_faces;      ///< the part's own faces (minus the ones opened for connectors)
};

/// The part layout (the same for every option value), in vertex order, for tests and renderers
/// that colour by part.
std::vector<SyntheticPart> synthetic_model_parts();

/// A few lines describing the model (sizes, parts, what each designed beta does).
std::string describe_synthetic_model(const SyntheticModelOptions& opts = {});

}  // namespace smplcap::body
