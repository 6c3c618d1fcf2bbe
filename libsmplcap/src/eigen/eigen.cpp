// SPDX-License-Identifier: BSD-3-Clause
// The Eigen face (eigen/eigen.h): copies between Eigen matrices and the torch API's tensors.
#include "smplcap/eigen/eigen.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstring>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/nets/hmr.h"

namespace smplcap::eigen {

namespace {
const auto f64 = torch::kDouble;

// [rows, cols] float64 tensor → row-major Eigen matrix (a copy).
template <typename M>
M to_matrix(const at::Tensor& t, int64_t rows, int64_t cols) {
  at::Tensor c = t.detach().to(torch::kCPU, f64).contiguous().reshape({rows, cols});
  M m(rows, cols);
  std::memcpy(m.data(), c.data_ptr<double>(), sizeof(double) * static_cast<size_t>(rows * cols));
  return m;
}

template <typename M>
M to_matrix(const at::Tensor& t) {
  const int64_t rows = t.size(0);
  return to_matrix<M>(t, rows, rows == 0 ? 0 : t.numel() / rows);
}

Eigen::VectorXd to_vector(const at::Tensor& t) {
  at::Tensor c = t.detach().to(torch::kCPU, f64).contiguous().reshape({-1});
  Eigen::VectorXd v(c.numel());
  std::memcpy(v.data(), c.data_ptr<double>(), sizeof(double) * static_cast<size_t>(c.numel()));
  return v;
}

at::Tensor to_tensor(const Eigen::VectorXd& v) {
  return torch::from_blob(const_cast<double*>(v.data()), {1, static_cast<int64_t>(v.size())}, f64).clone();
}
}  // namespace

BodyModel::BodyModel(const std::string& path_or_synthetic, int num_betas)
    : model_(std::make_shared<const body::SMPL>(body::load_body_model(path_or_synthetic, num_betas, torch::kDouble))) {}

BodyOutput BodyModel::forward(const Eigen::VectorXd& pose, const Eigen::VectorXd& betas, const Eigen::Vector3d& transl,
                              bool vertices) const {
  SMPLCAP_CHECK(pose.size() == 72, ConfigError, "eigen::BodyModel::forward: pose must have 72 values (24 joints × 3 "
                                                "axis-angle), got ", pose.size());
  SMPLCAP_CHECK(betas.size() <= model_->num_betas(), ConfigError, "eigen::BodyModel::forward: at most ",
                model_->num_betas(), " betas, got ", betas.size());
  SMPLCAP_CHECK(pose.allFinite() && betas.allFinite() && transl.allFinite(), ConfigError,
                "eigen::BodyModel::forward: pose, betas and transl must be finite");
  body::SMPLInput in;
  in.pose = to_tensor(pose);
  if (betas.size() > 0) in.betas = to_tensor(betas);
  in.transl = to_tensor(Eigen::VectorXd(transl));
  body::SMPLOutputOptions what;
  what.vertices(vertices);
  what.transforms(false);
  torch::NoGradGuard no_grad;
  const body::SMPLOutput out = model_->forward(in, what);
  BodyOutput r;
  if (vertices) r.vertices = to_matrix<Points>(out.vertices[0]);
  r.joints = to_matrix<Points>(out.joints[0]);
  r.keypoints = to_matrix<Points>(out.keypoints[0]);
  return r;
}

double BodyModel::height(const Eigen::VectorXd& betas) const {
  SMPLCAP_CHECK(betas.size() <= model_->num_betas() && betas.allFinite(), ConfigError,
                "eigen::BodyModel::height: at most ", model_->num_betas(), " finite betas, got ", betas.size());
  torch::NoGradGuard no_grad;
  at::Tensor b = torch::zeros({1, model_->num_betas()}, f64);
  if (betas.size() > 0) b.narrow(1, 0, betas.size()).copy_(to_tensor(betas));
  return model_->height(b).item<double>();
}

Faces BodyModel::faces() const {
  at::Tensor f = model_->faces().to(torch::kLong).contiguous();
  Faces m(f.size(0), 3);
  std::memcpy(m.data(), f.data_ptr<int64_t>(), sizeof(int64_t) * static_cast<size_t>(f.numel()));
  return m;
}

Points BodyModel::template_vertices() const { return to_matrix<Points>(model_->v_template()); }
int BodyModel::num_vertices() const { return static_cast<int>(model_->num_vertices()); }
int BodyModel::num_betas() const { return static_cast<int>(model_->num_betas()); }

Generator::Generator(const std::string& checkpoint) : hmr_(nets::HmrImpl::load(checkpoint)) { hmr_->eval(); }

int Generator::input_size() const { return static_cast<int>(hmr_->options.input_size()); }

Prediction Generator::predict(const std::uint8_t* rgb, int width, int height, const Eigen::Vector4d& box,
                              const BodyModel& body) const {
  SMPLCAP_CHECK(rgb != nullptr && width > 0 && height > 0, ConfigError,
                "eigen::Generator::predict: an RGB image needs pixels and a positive size, got ", width, "x", height);
  SMPLCAP_CHECK(box.allFinite() && box[2] > box[0] && box[3] > box[1], ConfigError,
                "eigen::Generator::predict: box must be finite x0, y0, x1, y1 with x1 > x0 and y1 > y0");
  // float [3, H, W] RGB in [0, 1]: predict()'s RGB input form.
  at::Tensor hwc = torch::from_blob(const_cast<std::uint8_t*>(rgb), {height, width, 3}, torch::kUInt8);
  at::Tensor image = hwc.permute({2, 0, 1}).to(torch::kFloat).div(255.0).contiguous();
  const nets::Prediction p =
      hmr_->predict({image}, {nets::PersonHint::from_box(box[0], box[1], box[2], box[3])},
                    nets::PredictOptions().smpl(&body.native()));
  Prediction r;
  r.camera = to_vector(p.cam[0]);
  r.pose = to_vector(p.pose[0]);
  r.betas = to_vector(p.betas[0]);
  r.joints = to_matrix<Points>(p.joints[0]);
  r.keypoints = to_matrix<Points>(p.keypoints3d[0]);
  r.keypoints_2d = to_matrix<Points2>(p.keypoints2d[0]);
  return r;
}

Motion read_capture_result(const std::string& path) {
  const io::CaptureResult c = io::read_capture_result(path);
  Motion m;
  const int64_t n = c.poses.size(0);
  m.poses = to_matrix<RowMatrix>(c.poses, n, 72);
  m.betas = to_matrix<RowMatrix>(c.betas.expand({n, c.betas.size(-1)}), n, c.betas.size(-1));
  m.cameras = to_matrix<RowMatrix>(c.cameras, n, 3);
  if (c.joints.defined() && c.joints.numel() > 0) m.joints = to_matrix<RowMatrix>(c.joints);
  if (c.keypoints_2d.defined() && c.keypoints_2d.numel() > 0) m.keypoints_2d = to_matrix<RowMatrix>(c.keypoints_2d);
  at::Tensor fi = c.frame_index.defined() ? c.frame_index.to(torch::kLong).contiguous() : torch::arange(n, torch::kLong);
  m.frame_index.assign(fi.data_ptr<int64_t>(), fi.data_ptr<int64_t>() + fi.numel());
  m.fps = c.frame_rate();
  m.image_width = static_cast<int>(c.image_width);
  m.image_height = static_cast<int>(c.image_height);
  return m;
}

}  // namespace smplcap::eigen
