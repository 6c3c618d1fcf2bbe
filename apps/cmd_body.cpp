// SPDX-License-Identifier: BSD-3-Clause
// Body-model subcommands: convert-model, make-synthetic-model, body-demo.
#include <torch/types.h>

#include <filesystem>
#include <fstream>

#include "commands.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/body/model_data.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/io/mesh.h"
#include "smplcap/render/overlay.h"

namespace fs = std::filesystem;

namespace smplcap::cli {
namespace {

bool known_model_ext(const std::string& p) {
  auto e = file_extension(p);
  return e == ".pkl" || e == ".npz" || e == ".h5" || e == ".hdf5";
}

// Writes the synthetic model: OUT with a model extension → that file; otherwise OUT is a folder
// that gets synthetic_smpl.{h5,npz,pkl}.
std::vector<std::string> write_synthetic(const std::string& out, int64_t num_betas, uint64_t seed) {
  body::SyntheticModelOptions o;
  o.num_betas = num_betas;
  o.seed = seed;
  auto model = body::make_synthetic_model(o);
  std::vector<std::string> paths;
  if (known_model_ext(out)) {
    paths.push_back(out);
  } else {
    for (const char* ext : {".h5", ".npz", ".pkl"}) paths.push_back((fs::path(out) / (std::string("synthetic_smpl") + ext)).string());
  }
  for (const auto& p : paths) {
    body::save_model_data(model, p);
    log_info("wrote ", p, " (", model.num_vertices(), " vertices, ", model.faces.size(0), " faces, ",
             model.num_betas(), " shape directions)");
  }
  return paths;
}

// A recognisable pose: arms raised a little, one knee bent, head turned (axis-angle, radians).
at::Tensor demo_pose() {
  auto pose = torch::zeros({1, 24, 3}, torch::kDouble);
  pose[0][16][2] = -0.6;  // left shoulder down a bit
  pose[0][17][2] = 0.9;   // right shoulder
  pose[0][19][1] = 1.2;   // right elbow
  pose[0][4][0] = 0.8;    // left knee
  pose[0][1][0] = -0.6;   // left hip
  pose[0][15][1] = 0.4;   // head turn
  return pose;
}

}  // namespace

void register_body_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto* cmd = app.add_subcommand("convert-model", "Convert an SMPL model file (.pkl/.npz/.h5) to another format");
    auto src = std::make_shared<std::string>();
    auto dst = std::make_shared<std::string>();
    cmd->add_option("IN", *src, "input model (.pkl, .npz, .h5)")->required();
    cmd->add_option("OUT", *dst, "output model (.h5, .npz, .pkl)")->required();
    cmd->callback([src, dst]() {
      body::convert_model(*src, *dst);
      log_info("converted ", *src, " -> ", *dst);
    });
  }
  {
    auto* cmd = app.add_subcommand("make-synthetic-model",
                                   "Write the deterministic synthetic SMPL-format model (not SMPL) for tests and demos");
    auto out = std::make_shared<std::string>();
    auto betas = std::make_shared<int64_t>(10);
    auto seed = std::make_shared<uint64_t>(0);
    cmd->add_option("OUT", *out, "a .h5/.npz/.pkl file, or a folder to get all three")->required();
    cmd->add_option("--num-betas", *betas, "shape directions (up to 300)");
    cmd->add_option("--seed", *seed, "seed for the shape directions beyond the first 10");
    cmd->callback([out, betas, seed]() { write_synthetic(*out, *betas, *seed); });
  }
  {
    auto* cmd = app.add_subcommand("body-demo", "Build the synthetic model (or load --model) and pose a body: OBJ + joints");
    auto model = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>("demo_out");
    cmd->add_option("--model", *model, "SMPL model file; default: the synthetic model, written to OUT");
    cmd->add_option("--out", *out, "output folder");
    cmd->callback([model, out]() {
      std::string path = *model;
      if (path.empty()) path = write_synthetic((fs::path(*out) / "synthetic_smpl.h5").string(), 10, 0).front();
      body::SMPL smpl(path, 10, torch::kDouble);
      auto betas = torch::zeros({1, 10}, torch::kDouble);
      auto res = smpl.forward({betas, {}, {}, {}, demo_pose()});
      auto rest = smpl.forward({betas});
      io::write_obj((fs::path(*out) / "rest.obj").string(), rest.vertices[0], smpl.faces());
      io::write_obj((fs::path(*out) / "posed.obj").string(), res.vertices[0], smpl.faces());
      auto h = smpl.height(betas).item<double>();
      std::ostringstream js;
      js << "{\n  \"model\": \"" << path << "\",\n  \"height_m\": " << h << ",\n  \"joints\": {";
      auto j = res.joints[0].contiguous();
      const auto& names = body::smpl_joint_names();
      for (int64_t i = 0; i < j.size(0); ++i)
        js << (i ? "," : "") << "\n    \"" << names[i] << "\": [" << j[i][0].item<double>() << ", "
           << j[i][1].item<double>() << ", " << j[i][2].item<double>() << "]";
      js << "\n  }\n}\n";
      write_file_atomically((fs::path(*out) / "posed_joints.json").string(), js.str());
      // A picture of the posed body next to the rest pose (RGB from the rasteriser → BGR file).
      auto view = [&](const at::Tensor& v) {
        return render::render_body_view(v, smpl.faces(), smpl.lbs_weights(), 512).flip(2);
      };
      render::write_image((fs::path(*out) / "posed.png").string(),
                          torch::cat({view(rest.vertices[0]), view(res.vertices[0])}, 1));
      log_info("posed body: ", smpl.num_vertices(), " vertices, height ", h, " m; wrote ", *out,
               "/{rest.obj, posed.obj, posed_joints.json, posed.png}");
    });
  }
  (void)global;
}

}  // namespace smplcap::cli
