// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The Eigen face: the body model, single-image prediction and capture results as Eigen matrices,
/// for C++ apps that do not use torch types (robotics, graphics). This header includes Eigen and
/// the standard library only, so code that uses it compiles without libtorch's headers; it links
/// to the same library (`smplcap::smplcap`), whose torch API does the work.
///
/// Example:
/// \code
///   #include <smplcap/eigen/eigen.h>
///   smplcap::eigen::BodyModel body("synthetic");        // or "SMPL_NEUTRAL.pkl"
///   Eigen::VectorXd pose = Eigen::VectorXd::Zero(72), betas = Eigen::VectorXd::Zero(10);
///   pose(16 * 3 + 2) = -1.2;                              // left shoulder (joint 16) about z
///   smplcap::eigen::BodyOutput out = body.forward(pose, betas);
///   out.vertices;   // [6890, 3] metres, row-major
///   smplcap::eigen::Generator generator("generator.pt");
///   smplcap::eigen::Prediction p = generator.predict(rgb, width, height, {x0, y0, x1, y1}, body);
///   smplcap::eigen::Motion m = smplcap::eigen::read_capture_result("out/result.h5");
///   m.poses.row(0);  // frame 0's 72 axis-angle values
/// \endcode
/// Every matrix is a double-precision copy: changing one changes nothing in the library. Errors are
/// the library's (smplcap::Error and its subclasses, core/error.h).
#pragma once
#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace smplcap {
namespace body {
class SMPL;
}
namespace nets {
class HmrImpl;
}
}  // namespace smplcap

namespace smplcap::eigen {

/// [N, 3] points (one per row), metres.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// [N, 2] image points, pixels.
using Points2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
/// [F, 3] triangle vertex indices.
using Faces = Eigen::Matrix<int64_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// Row-major dense matrix (one frame per row for motions).
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One posed body (body::SMPL::forward).
struct BodyOutput {
  Points vertices;   ///< [6890, 3] (empty when not requested)
  Points joints;     ///< [24, 3] SMPL joints
  Points keypoints;  ///< [19, 3] LSP-14 + 5 face points
};

/// The SMPL body model (body::SMPL, float64).
class BodyModel {
 public:
  /// An SMPL-format model file (.pkl, .npz, .h5), or "synthetic" for the built-in stand-in
  /// (body/synthetic.h). `num_betas` shape coefficients are kept (≤ 0: all of the file's).
  explicit BodyModel(const std::string& path_or_synthetic, int num_betas = 10);
  /// `pose`: 72 axis-angle values (global orientation, then the 23 body joints); `betas`: up to
  /// num_betas() coefficients (missing ones are 0); `transl`: the model origin's translation.
  BodyOutput forward(const Eigen::VectorXd& pose, const Eigen::VectorXd& betas,
                     const Eigen::Vector3d& transl = Eigen::Vector3d::Zero(), bool vertices = true) const;
  /// The height f_h(β) (SPEC.md §1): vertical extent of the shaped rest mesh, metres.
  double height(const Eigen::VectorXd& betas) const;
  Faces faces() const;
  /// [6890, 3] rest template.
  Points template_vertices() const;
  int num_vertices() const;
  int num_betas() const;
  /// The model behind this face, for code that mixes in the torch API.
  const body::SMPL& native() const { return *model_; }

 private:
  std::shared_ptr<const body::SMPL> model_;
};

/// A single-image prediction (nets::Prediction of one image).
struct Prediction {
  Eigen::Vector3d camera;  ///< s, tx, ty (normalised crop coordinates, Eq. 3)
  Eigen::VectorXd pose;    ///< [72] axis-angle, global orientation first (camera frame)
  Eigen::VectorXd betas;   ///< [10]
  Points joints;           ///< [24, 3] SMPL joints, model frame
  Points keypoints;        ///< [19, 3]
  Points2 keypoints_2d;    ///< [19, 2] projected into the image, pixels
};

/// A trained generator (nets::HmrImpl::load) in eval mode.
class Generator {
 public:
  /// A checkpoint written by `smplcap train` / nets::save_checkpoint.
  explicit Generator(const std::string& checkpoint);
  /// `rgb`: height × width × 3 bytes, interleaved R, G, B, rows top to bottom; `box`: the person's
  /// x0, y0, x1, y1 in pixels (the crop of SPEC.md §5 is made around it).
  Prediction predict(const std::uint8_t* rgb, int width, int height, const Eigen::Vector4d& box,
                     const BodyModel& body) const;
  /// The crop side the network takes (pixels).
  int input_size() const;

 private:
  std::shared_ptr<nets::HmrImpl> hmr_;
};

/// A capture result's per-frame motion (io::CaptureResult), one frame per row.
struct Motion {
  RowMatrix poses;    ///< [N, 72] axis-angle, global orientation first (camera frame)
  RowMatrix betas;    ///< [N, 10]
  RowMatrix cameras;  ///< [N, 3] s, tx, ty
  RowMatrix joints;   ///< [N, 72] the 24 SMPL joints of each frame, x y z in turn (model frame, m)
  RowMatrix keypoints_2d;            ///< [N, 38] the 19 keypoints' pixels, x y in turn
  std::vector<std::int64_t> frame_index;  ///< [N] video frame of each row
  double fps = 30;                   ///< frames per second (30 when the file does not say)
  int image_width = 0, image_height = 0;
};

/// Reads a result file (`smplcap capture`'s result.h5; io/capture_result.h).
Motion read_capture_result(const std::string& path);

}  // namespace smplcap::eigen
