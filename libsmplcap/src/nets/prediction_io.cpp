// SPDX-License-Identifier: BSD-3-Clause
// Writing single-image predictions (smplcap predict; nets/prediction_io.h).
#include "smplcap/nets/prediction_io.h"

#include <torch/torch.h>

#include <nlohmann/json.hpp>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/hdf5.h"

namespace smplcap::nets {

void write_prediction(const Prediction& p, int64_t index, const std::string& base, const std::string& image) {
  SMPLCAP_CHECK(p.theta.defined() && index >= 0 && index < p.theta.size(0), ConfigError, base,
                ": write_prediction: sample ", index, " out of range (", p.theta.defined() ? p.theta.size(0) : 0,
                " predictions)");
  SMPLCAP_CHECK(p.joints.defined() && p.keypoints2d.defined(), ConfigError, base,
                ": write_prediction needs the body-model outputs (call predict() with an SMPL model)");
  const auto one = [&](const at::Tensor& t) { return t.defined() ? t.narrow(0, index, 1).detach().cpu() : t; };
  const auto vec = [](const at::Tensor& t) {
    auto c = t.contiguous().to(torch::kDouble);
    return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  };
  nlohmann::json j = {{"image", image},
                      {"theta", vec(p.theta[index])},
                      {"cam", vec(p.cam[index])},
                      {"pose", vec(p.pose[index])},
                      {"betas", vec(p.betas[index])},
                      {"joints", vec(p.joints[index])},
                      {"keypoints3d", vec(p.keypoints3d[index])},
                      {"keypoints2d", vec(p.keypoints2d[index])},
                      {"crop_center", vec(p.crop_center[index])},
                      {"crop_scale", p.crop_scale[index].item<double>()},
                      {"theta_layout", "s tx ty | global_orient 3 | body_pose 69 | betas 10"}};
  if (p.crop_to_image.defined()) j["crop_to_image"] = vec(p.crop_to_image[index]);
  write_file_atomically(base + "_smpl.json", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace));
  io::H5File::create_atomic(base + "_smpl.h5", [&](io::H5File& f) {
    f.write("theta", one(p.theta));
    f.write("cam", one(p.cam));
    f.write("pose", one(p.pose));
    f.write("betas", one(p.betas));
    f.write("joints", one(p.joints));
    f.write("keypoints3d", one(p.keypoints3d));
    f.write("keypoints2d", one(p.keypoints2d));
    f.write("crop_center", one(p.crop_center));
    f.write("crop_scale", one(p.crop_scale));
    if (p.crop_to_image.defined()) f.write("crop_to_image", one(p.crop_to_image));
    if (p.vertices.defined()) f.write("vertices", one(p.vertices));
    if (!image.empty()) f.write_attribute("/", "image", image);
  });
}

}  // namespace smplcap::nets
