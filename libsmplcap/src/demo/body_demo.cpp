// SPDX-License-Identifier: BSD-3-Clause
// The body model on its own: rest and posed meshes, joints and a picture (demo/body_demo.h).
#include "smplcap/demo/body_demo.h"

#include <torch/types.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/io/image.h"
#include "smplcap/io/mesh.h"
#include "smplcap/render/overlay.h"

namespace fs = std::filesystem;

namespace smplcap::demo {

at::Tensor body_demo_pose() {
  at::Tensor pose = torch::zeros({1, 24, 3}, torch::kDouble);
  pose[0][16][2] = -0.6;  // left shoulder down a bit
  pose[0][17][2] = 0.9;   // right shoulder
  pose[0][19][1] = 1.2;   // right elbow
  pose[0][4][0] = 0.8;    // left knee
  pose[0][1][0] = -0.6;   // left hip
  pose[0][15][1] = 0.4;   // head turn
  return pose;
}

BodyDemoReport run_body_demo(const BodyDemoOptions& o) {
  BodyDemoReport r;
  const fs::path out(o.out());
  r.model = o.model();
  if (r.model.empty()) {
    fs::create_directories(o.out());
    r.model = body::write_synthetic_model((out / "synthetic_smpl.h5").string()).front();
    r.files.push_back(r.model);
  }
  const body::SMPL smpl = body::load_body_model(r.model, 10, torch::kDouble);  // a file or "synthetic"
  fs::create_directories(o.out());  // after the model loaded: a bad --model leaves no output folder
  const at::Tensor betas = torch::zeros({1, 10}, torch::kDouble);
  body::SMPLInput posed_in;
  posed_in.betas = betas;
  posed_in.pose = body_demo_pose().view({1, 72});
  const body::SMPLOutput posed = smpl.forward(posed_in);
  body::SMPLInput rest_in;
  rest_in.betas = betas;
  const body::SMPLOutput rest = smpl.forward(rest_in);
  auto file = [&](const char* name) {
    r.files.push_back((out / name).string());
    return r.files.back();
  };
  io::write_obj(file("rest.obj"), rest.vertices[0], smpl.faces());
  io::write_obj(file("posed.obj"), posed.vertices[0], smpl.faces());
  r.height_m = smpl.height(betas).item<double>();
  r.num_vertices = smpl.num_vertices();
  r.joints = posed.joints[0].contiguous();
  nlohmann::ordered_json joints = nlohmann::ordered_json::object();
  const auto& names = body::smpl_joint_names();
  for (int64_t i = 0; i < r.joints.size(0); ++i)
    joints[names[size_t(i)]] = {r.joints[i][0].item<double>(), r.joints[i][1].item<double>(), r.joints[i][2].item<double>()};
  const nlohmann::ordered_json j = {{"model", r.model}, {"height_m", r.height_m}, {"joints", joints}};
  write_file_atomically(file("posed_joints.json"), j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  // The rest pose beside the posed body (RGB from the rasteriser).
  auto view = [&](const at::Tensor& v) { return render::render_body_view(v, smpl.faces(), smpl.lbs_weights(), 512); };
  io::write_image(file("posed.png"), torch::cat({view(rest.vertices[0]), view(posed.vertices[0])}, 1));
  log_info("posed body: ", r.num_vertices, " vertices, height ", r.height_m, " m; wrote ", o.out(),
           "/{rest.obj, posed.obj, posed_joints.json, posed.png}");
  return r;
}

}  // namespace smplcap::demo
