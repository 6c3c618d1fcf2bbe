// SPDX-License-Identifier: BSD-3-Clause
// Network subcommands: import-weights, init-checkpoint, predict.
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "smplcap/body/smpl.h"
#include "smplcap/core/error.h"
#include "smplcap/render/overlay.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/openpose.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/nets/weights.h"

namespace fs = std::filesystem;

namespace smplcap::cli {
namespace {

int64_t depth_of(const std::string& backbone) {
  if (backbone == "resnet18") return 18;
  if (backbone == "resnet34") return 34;
  if (backbone == "resnet50") return 50;
  throw ConfigError(str("--backbone must be resnet18, resnet34 or resnet50, got ", backbone));
}

/// The first person's keypoints [J, 3] of an OpenPose JSON file (io/openpose.h reads it).
at::Tensor read_openpose_first_person(const std::string& path) {
  auto people = io::read_openpose_file(path);
  SMPLCAP_CHECK(people.size(0) > 0, FormatError, path, ": no people in this OpenPose file");
  return people[0];
}

at::Tensor mat_to_tensor(const cv::Mat& img) {
  cv::Mat bgr;
  if (img.channels() == 1) cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  else if (img.channels() == 4) cv::cvtColor(img, bgr, cv::COLOR_BGRA2BGR);
  else bgr = img;
  return torch::from_blob(bgr.data, {bgr.rows, bgr.cols, 3}, {int64_t(bgr.step[0]), 3, 1}, torch::kUInt8).clone();
}

}  // namespace

void register_nets_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto* cmd = app.add_subcommand("import-weights",
                                   "Convert a torchvision ResNet state dict (.pth) into the library's format (.npz or .pt)");
    auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto backbone = std::make_shared<std::string>("resnet50");
    cmd->add_option("IN", *in, "torchvision .pth (torch.save zip of an OrderedDict)")->required();
    cmd->add_option("OUT", *out, "output state dict (.npz, or a torch archive for any other extension)")->required();
    cmd->add_option("--backbone", *backbone, "check the weights against this encoder (resnet18/34/50)");
    cmd->callback([in, out, backbone]() {
      auto sd = nets::read_state_dict(*in);
      nets::ResNet net(nets::ResNetOptions().depth(depth_of(*backbone)));
      const auto n = nets::load_state_dict(*net, sd, /*strict=*/true, {"fc."}, *in);
      nets::save_state_dict(*out, nets::module_state_dict(*net));
      log_info("imported ", n, " tensors from ", *in, " -> ", *out);
    });
  }
  {
    auto* cmd = app.add_subcommand("init-checkpoint", "Write a checkpoint of a freshly initialised generator");
    auto out = std::make_shared<std::string>();
    auto backbone = std::make_shared<std::string>("resnet50");
    auto weights = std::make_shared<std::string>(), mean = std::make_shared<std::string>();
    auto seed = std::make_shared<int64_t>(0);
    cmd->add_option("OUT", *out, "checkpoint file")->required();
    cmd->add_option("--backbone", *backbone, "resnet18, resnet34 or resnet50");
    cmd->add_option("--encoder-weights", *weights, "torchvision state dict for the encoder");
    cmd->add_option("--mean-params", *mean, "smpl_mean_params.npz or neutral_smpl_mean_params.h5");
    cmd->add_option("--seed", *seed, "random seed");
    cmd->callback([=]() {
      torch::manual_seed(uint64_t(*seed));
      nets::Hmr hmr(nets::HmrOptions().depth(depth_of(*backbone)).encoder_weights(*weights).mean_params(*mean));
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
      cv::Mat img = cv::imread(a->image, cv::IMREAD_COLOR);
      SMPLCAP_CHECK(!img.empty(), IoError, "cannot read image ", a->image);
      auto image = mat_to_tensor(img);
      nets::PersonHint hint;
      if (!a->keypoints.empty()) hint = nets::PersonHint::from_keypoints(read_openpose_first_person(a->keypoints));
      else if (a->box.size() == 4) hint = nets::PersonHint::from_box(a->box[0], a->box[1], a->box[2], a->box[3]);
      else hint = nets::PersonHint::from_box(0, 0, img.cols, img.rows);
      auto hmr = nets::HmrImpl::load(a->checkpoint);
      body::SMPL smpl(a->model);
      auto p = hmr->predict({image}, {hint}, &smpl, a->vertices);
      fs::create_directories(a->out);
      const auto stem = fs::path(a->image).stem().string();
      const auto base = (fs::path(a->out) / stem).string();
      // JSON
      auto vec = [](const at::Tensor& t) {
        auto c = t.contiguous().to(torch::kDouble);
        return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
      };
      nlohmann::json j = {{"image", a->image},
                          {"theta", vec(p.theta[0])},
                          {"cam", vec(p.cam[0])},
                          {"pose", vec(p.pose[0])},
                          {"betas", vec(p.betas[0])},
                          {"joints", vec(p.joints[0])},
                          {"keypoints3d", vec(p.keypoints3d[0])},
                          {"keypoints2d", vec(p.keypoints2d[0])},
                          {"crop_center", vec(p.crop_center[0])},
                          {"crop_scale", p.crop_scale[0].item<double>()},
                          {"theta_layout", "s tx ty | global_orient 3 | body_pose 69 | betas 10"}};
      write_file_atomically(base + "_smpl.json", j.dump(2));
      // HDF5
      io::H5File::create_atomic(base + "_smpl.h5", [&](io::H5File& f) {
        f.write("theta", p.theta);
        f.write("cam", p.cam);
        f.write("pose", p.pose);
        f.write("betas", p.betas);
        f.write("joints", p.joints);
        f.write("keypoints3d", p.keypoints3d);
        f.write("keypoints2d", p.keypoints2d);
        f.write("crop_center", p.crop_center);
        f.write("crop_scale", p.crop_scale);
        if (p.vertices.defined()) f.write("vertices", p.vertices);
      });
      // Overlay: projected keypoints (green) and LSP-14 bones (BGR, as OpenCV read the image).
      render::write_image(base + "_overlay.png", render::draw_keypoints(image, p.keypoints2d[0]));
      log_info("wrote ", base, "_smpl.json, _smpl.h5, _overlay.png");
    });
  }
}

}  // namespace smplcap::cli
