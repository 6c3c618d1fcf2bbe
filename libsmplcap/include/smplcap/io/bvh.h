// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// BVH motion capture files (FORMATS.md §8): reading and writing. Their forward kinematics is
/// body/bvh_kinematics.h.
///
/// The reader is tolerant: tokens may be separated by any whitespace (tabs, CRLF and LF mixed in
/// one file), keywords are matched case-insensitively, `{`/`}` may touch a name, each joint may list
/// 0–6 channels in any order (3 rotations or 3 positions + 3 rotations in practice), `End Site`
/// blocks carry only an OFFSET. Motion data must hold one frame per line. Errors are FormatError
/// naming the file and line.
///
/// Example:
/// \code
///   smplcap::io::Bvh walk = smplcap::io::read_bvh("cmu_12_01_walk.bvh");
///   walk.joints.size();                                  // 31
///   walk.num_frames;                                     // 524
///   smplcap::io::write_bvh(walk, "copy.bvh");
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::io {

/// One ROOT or JOINT of the hierarchy.
struct BvhJoint {
  std::string name;
  int parent = -1;                          ///< index into Bvh::joints; -1 for a ROOT
  std::array<double, 3> offset{{0, 0, 0}};  ///< OFFSET from the parent joint (file units)
  /// Channel names in file order, spelled canonically ("Xposition", ..., "Zrotation").
  std::vector<std::string> channels;
};

/// An `End Site`: a fixed point (e.g. head top, finger tip) attached to a joint.
struct BvhEndSite {
  int parent = -1;                          ///< the joint it belongs to
  std::array<double, 3> offset{{0, 0, 0}};  ///< OFFSET from that joint (file units)
};

/// A whole BVH file.
struct Bvh {
  /// Joints in declaration (depth-first) order: joints[j].parent < j, and the motion columns follow
  /// this order.
  std::vector<BvhJoint> joints;
  /// End sites ordered by parent joint (file order among the end sites of one joint).
  std::vector<BvhEndSite> end_sites;
  int64_t num_frames = 0;
  double frame_time = 0;  ///< seconds per frame (`Frame Time:`)
  at::Tensor motion;      ///< [F, C] float64, C = num_channels(), channel values in file order
  std::string source;     ///< the file it was read from ("" when built in memory)

  /// C: total number of channels.
  int64_t num_channels() const;
  /// First motion column of each joint [J].
  std::vector<int64_t> channel_offsets() const;
  /// Index of the joint named exactly `name`, or -1.
  int find_joint(const std::string& name) const;
  /// Checks the structure (parents depth-first, known distinct channel names, motion [F, C],
  /// end-site parents in order); ConfigError naming `what` otherwise.
  void validate(const std::string& what) const;
};

/// Reads a BVH file. IoError when it cannot be read; FormatError naming the file and line when its
/// content is not BVH.
Bvh read_bvh(const std::string& path);
/// Parses BVH text; `what` names it in error messages (e.g. the file name).
Bvh parse_bvh(const std::string& text, const std::string& what);

struct BvhWriteOptions {
  /// Decimals of every number; -1 = the shortest text that reads back to the identical double.
  TORCH_ARG(int, precision) = -1;
};

/// BVH text of `bvh` (tab indentation, LF line endings, one frame per line). ConfigError when
/// bvh.validate() fails.
std::string format_bvh(const Bvh& bvh, const BvhWriteOptions& options = {});
/// Writes `bvh` to `path` atomically; with the default options read_bvh gives back equal values.
void write_bvh(const Bvh& bvh, const std::string& path, const BvhWriteOptions& options = {});

}  // namespace smplcap::io
