// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Dataset readers (FORMATS.md §1–5). Each takes the dataset as the user has it on disk: either the
/// annotation file itself or the dataset's root folder (then the usual file name inside it is
/// used), and returns Annotations in the common 19-keypoint form (joints.h) with original-pixel
/// coordinates. Errors name the file and, where it applies, the sample.
///
/// Example:
/// \code
///   auto lsp = smplcap::data::read_lsp("/data/lspet_dataset");  // joints.mat + images/im%05d.jpg
///   lsp.size();            // 10000
///   lsp.at(0).keypoints2d; // [19, 3]
/// \endcode
#pragma once

#include <array>
#include <string>
#include <vector>

#include "smplcap/data/annotations.h"

namespace smplcap::data {

/// LSP (`joints.mat` 3×14×N, flag 0 = visible) or LSP-extended (14×3×N, flag 1 = visible), told
/// apart by the matrix layout. `path`: the .mat or a folder holding `joints.mat`. Images:
/// `images/im%04d.jpg` (LSP) / `images/im%05d.jpg` (LSP-ext), 1-based. Visibility = the file's
/// visible flag (HMR's reading); the 5 face points are missing.
Annotations read_lsp(const std::string& path, const ReaderOptions& options = {});

/// Writes LSP (`extended` = false: 3×14×N, flag 0 = visible) or LSP-ext (14×3×N, 1 = visible)
/// `joints.mat` from the first 14 keypoints of `ann` (MAT 5, zlib), atomically.
void write_lsp(const Annotations& ann, const std::string& path, bool extended);

/// MPII in the stacked-hourglass HDF5 layout (`annot/train.h5`, `valid.h5`, `test.h5`): `path`
/// the .h5 or a root holding `annot/valid.h5`... (pass the file to choose the split). Images:
/// `<root>/images/<imgname>` where root is the folder above `annot/`. Visibility = 1 for every
/// annotated joint (part ≠ (0,0)), as HMR and SPIN do; the file's `visible` flag marks only the
/// unoccluded ones. center/scale are the stored (already adjusted) values.
Annotations read_mpii_h5(const std::string& path, const ReaderOptions& options = {});
/// Writes the stacked-hourglass layout (center, scale, part, visible, imgname as 13+-byte fixed
/// strings, index, person, normalize, torsoangle) from `ann` (MPII-16 from the 19 keypoints).
void write_mpii_h5(const Annotations& ann, const std::string& path);

/// MPII official release `mpii_human_pose_v1_u12_1.mat` (struct RELEASE): every annotated person
/// with joints (train images only unless `include_test`). Images: `<root>/images/<name>`.
Annotations read_mpii_mat(const std::string& path, const ReaderOptions& options = {},
                          bool include_test = false);

/// COCO person keypoints JSON: one sample per non-crowd person annotation with at least
/// `min_keypoints` labelled keypoints. COCO v > 0 (labelled, visible or not) → visibility 1.
/// Neck and head top are missing. center = bbox centre, scale = 1.2·max(w,h)/200 (SPIN).
/// `path`: the JSON, or a root with `annotations/person_keypoints_train2017.json`. Images:
/// `<root>/<split>2017/<file_name>` when the JSON is under `annotations/`, else next to the JSON.
Annotations read_coco(const std::string& path, const ReaderOptions& options = {}, int min_keypoints = 0);
/// Writes a COCO person keypoints JSON (images, annotations, categories) for `ann`.
void write_coco(const Annotations& ann, const std::string& path, const std::vector<int>& image_sizes_wh = {});

/// SPIN-style preprocessed `.npz` (imgname, center, scale, part [N,24,3] or [N,17,3] or [N,14,3],
/// optional S [N,24|17,4], pose [N,72], shape [N,10], has_smpl): accepted for any dataset. Images
/// relative to options.image_root (default: the npz's folder). `dataset` names the result.
Annotations read_spin_npz(const std::string& path, const ReaderOptions& options = {},
                          const std::string& dataset = "");
/// Writes SPIN's layout (part/S as 24 joints via the SPIN-24 map, has_smpl), atomically.
void write_spin_npz(const Annotations& ann, const std::string& path);

/// Human3.6M in the HMR/SPIN-style HDF5 layout: `imgname` (strings), `center` [N,2], `scale` [N],
/// `part` [N,24|17|14,3] (or [N,J,2] + optional `visible`), `S` [N,J,3|4] (metres; values over 50
/// are taken as millimetres), optional `pose` [N,72], `shape` [N,10], `has_smpl`. A `.npz` is read
/// with read_spin_npz. 3D joint sets are recognised by J: 24 = SPIN-24, 17 = H36M-17, 14 = LSP.
Annotations read_h36m(const std::string& path, const ReaderOptions& options = {});
/// Writes the HDF5 layout read_h36m reads (SPIN-24 joints).
void write_h36m_h5(const Annotations& ann, const std::string& path);

/// One camera of an MPI-INF-3DHP `camera.calibration` file.
struct CameraCalibration {
  std::string name;                 ///< the `name` field ("0", "1", ...)
  int width = 0, height = 0;        ///< `size` (px)
  std::array<double, 16> intrinsic{};  ///< row-major 4×4: [fx 0 cx 0; 0 fy cy 0; 0 0 1 0; 0 0 0 1]
  std::array<double, 16> extrinsic{};  ///< row-major 4×4 world → camera, translation in mm
  double fx() const { return intrinsic[0]; }
  double fy() const { return intrinsic[5]; }
  double cx() const { return intrinsic[2]; }
  double cy() const { return intrinsic[6]; }
};

/// Reads an MPI-INF-3DHP `camera.calibration` (FORMATS.md §5): a header line, then 7 lines per
/// camera: `name <id>`, `sensor w h`, `size w h`, `animated 0`, `intrinsic` + 16 values,
/// `extrinsic` + 16 values, `radial`. Parsed by key (unknown keys ignored), cameras in file order.
/// IoError when missing; FormatError naming file and line for a field without its 16 (or 2) values
/// or a camera without intrinsic/extrinsic.
std::vector<CameraCalibration> read_mpi_inf_3dhp_calibration(const std::string& path);

/// MPI-INF-3DHP training `annot.mat` (annot2/annot3 cells per camera, 28 joints): `path` the
/// annot.mat of one S<i>/Seq<j>; every `frame_step`-th frame of the listed cameras. Images:
/// `imageFrames/video_<cam>/frame_%06d.jpg` next to annot.mat. 3D in metres.
/// Intrinsics (fx, fy, cx, cy per sample) come from `camera.calibration` next to annot.mat: camera
/// c of annot.mat is the calibration block named `c` (else the c-th block). Without that file the
/// intrinsics stay 0, or, with `require_calibration`, IoError naming the missing file.
Annotations read_mpi_inf_3dhp(const std::string& path, const ReaderOptions& options = {},
                              int frame_step = 10, bool require_calibration = false);

/// An iPi-style multi-camera mocap set with subject heights (SPEC.md §5; layout in
/// docs/datasets.md): `path` is the root holding one folder per sequence, or one sequence folder.
/// Each sequence folder holds `motion.bvh` (the mocap), `subject.json` (`height_m`, `cameras`:
/// name, K 3×3, R 3×3, t [3] in metres with x_cam = R·(bvh_unit·x_bvh) + t, optional width/height,
/// optional `first_frame`) and `frames/<camera>/frame_%06d.jpg`, where image index
/// first_frame + f shows BVH frame f. One sample per camera and every `frame_step`-th BVH frame
/// (sequences in name order, then cameras in file order, then frames). 3D keypoints: BVH forward
/// kinematics through the name table of bvh_keypoints.h, × `bvh_unit` (metres per BVH unit;
/// 0.01 = a file in cm), in the camera's frame; 2D: their projection with K, visible where the
/// keypoint exists, lies in front of the camera and (when width/height are given) inside the
/// image. has_3d = has_height = 1, has_smpl = 0, dataset "ipi".
Annotations read_ipi(const std::string& path, const ReaderOptions& options = {}, int frame_step = 1,
                     double bvh_unit = 0.01);

/// Mocap SMPL parameters for the discriminator: HDF5 or `.npz` with `poses`|`pose` [N,72+] and
/// optional `betas`|`shape` [N,10+] (or [10] for one subject, broadcast — AMASS style). Extra
/// pose columns (AMASS hands: 156) are cut to the first 72.
MocapSet read_mocap(const std::string& path);
/// Writes `pose` and `shape` as a `.npz` or `.h5` by extension.
void write_mocap(const MocapSet& set, const std::string& path);

/// Reads any of the above by extension / layout: `format` = "lsp", "mpii", "mpii_mat", "coco",
/// "spin", "h36m", "3dhp", "ipi", or "auto" (decided by the file's extension and keys; a folder with
/// `motion.bvh`, or with sequence folders holding one, is "ipi").
Annotations read_annotations(const std::string& path, const std::string& format = "auto",
                             const ReaderOptions& options = {});

}  // namespace smplcap::data
