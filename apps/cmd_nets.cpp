// SPDX-License-Identifier: BSD-3-Clause
// Network subcommands: import-weights, init-checkpoint, predict.
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "commands.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/render/overlay.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/io/image.h"
#include "smplcap/io/openpose.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/nets/prediction_io.h"
#include "smplcap/nets/weights.h"

namespace fs = std::filesystem;

namespace smplcap::cli {
namespace {

/// The first person's keypoints [J, 3] of an OpenPose JSON file (io/openpose.h reads it).
at::Tensor read_openpose_first_person(const std::string& path) {
  auto people = io::read_openpose_file(path);
  SMPLCAP_CHECK(people.size(0) > 0, FormatError, path, ": no people in this OpenPose file");
  return people[0];
}


}  // namespace

void register_nets_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto* cmd = app.add_subcommand("import-weights",
                                   "Convert a torchvision ResNet state dict (.pth) into the library's format (.npz or .pt)");
    auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto depth = std::make_shared<int64_t>(50);
    cmd->add_option("IN", *in, "torchvision .pth (torch.save zip of an OrderedDict)")->required();
    cmd->add_option("OUT", *out, "output state dict (.npz, or a torch archive for any other extension)")->required();
    cmd->add_option("--depth", *depth, "check the weights against this encoder's ResNet depth")
        ->check(CLI::IsMember({18, 34, 50}));
    cmd->callback([in, out, depth]() {
      auto sd = nets::read_state_dict(*in);
      nets::ResNet net(nets::ResNetOptions().depth(*depth));
      const auto n = nets::load_state_dict(*net, sd, /*strict=*/true, {"fc."}, *in);
      nets::save_state_dict(*out, nets::module_state_dict(*net));
      log_info("imported ", n, " tensors from ", *in, " -> ", *out);
    });
  }
  {
    auto* cmd = app.add_subcommand("init-checkpoint", "Write a checkpoint of a freshly initialised generator");
    auto out = std::make_shared<std::string>();
    auto depth = std::make_shared<int64_t>(50);
    auto weights = std::make_shared<std::string>(), mean = std::make_shared<std::string>();
    auto seed = std::make_shared<int64_t>(0);
    cmd->add_option("OUT", *out, "checkpoint file")->required();
    auto input_size = std::make_shared<int64_t>(224);
    cmd->add_option("--depth", *depth, "the encoder's ResNet depth")->check(CLI::IsMember({18, 34, 50}));
    cmd->add_option("--input-size", *input_size, "the square crop side the network takes (px)")
        ->check(CLI::Range(int64_t(32), int64_t(4096)));
    cmd->add_option("--encoder-weights", *weights, "torchvision state dict for the encoder");
    cmd->add_option("--mean-params", *mean, "smpl_mean_params.npz or neutral_smpl_mean_params.h5");
    cmd->add_option("--seed", *seed, "random seed");
    cmd->callback([=]() {
      torch::manual_seed(uint64_t(*seed));
      nets::Hmr hmr(nets::HmrOptions().depth(*depth).input_size(*input_size).encoder_weights(*weights).mean_params(*mean));
      nets::Discriminator disc;
      nets::save_checkpoint(*out, *hmr, disc.get());
      log_info("wrote ", *out);
    });
  }
  {
    auto* cmd = app.add_subcommand("predict", "Single-image inference: SMPL parameters, keypoints and an overlay");
    struct Args {
      std::string checkpoint, model, image, keypoints, out;
      std::vector<double> box;
      bool vertices = false;
    };
    auto a = std::make_shared<Args>();
    cmd->add_option("--checkpoint", a->checkpoint, "generator checkpoint")->required();
    cmd->add_option("--model", a->model, "SMPL model file (.pkl, .npz, .h5)")->required();
    cmd->add_option("--image", a->image, "input image")->required();
    cmd->add_option("--keypoints", a->keypoints, "OpenPose JSON; its first person's keypoint box locates the person");
    cmd->add_option("--box", a->box, "person box x0 y0 x1 y1 in pixels (default: the whole image)")->expected(4);
    cmd->add_flag("--vertices", a->vertices, "also write the mesh vertices");
    cmd->add_option("--out", a->out, "output folder")->required();
    cmd->callback([a]() {
      const at::Tensor image = io::read_image(a->image);  // RGB, as predict() and the drawing take
      nets::PersonHint hint;
      if (!a->keypoints.empty()) hint = nets::PersonHint::from_keypoints(read_openpose_first_person(a->keypoints));
      else if (a->box.size() == 4) hint = nets::PersonHint::from_box(a->box[0], a->box[1], a->box[2], a->box[3]);
      else hint = nets::PersonHint::from_box(0, 0, double(image.size(1)), double(image.size(0)));
      auto hmr = nets::HmrImpl::load(a->checkpoint);
      body::SMPL smpl = body::load_body_model(a->model);  // a file or "synthetic"
      auto p = hmr->predict({image}, {hint}, nets::PredictOptions().smpl(&smpl).vertices(a->vertices));
      const auto base = (fs::path(a->out) / fs::path(a->image).stem()).string();
      nets::write_prediction(p, 0, base, a->image);
      // Overlay: projected keypoints (green) and LSP-14 bones.
      io::write_image(base + "_overlay.png", render::draw_keypoints(image, p.keypoints2d[0]));
      log_info("wrote ", base, "_smpl.json, _smpl.h5, _overlay.png");
    });
  }
}

}  // namespace smplcap::cli
