// SPDX-License-Identifier: BSD-3-Clause
// Keypoints subcommand: detect: video or image folder → OpenPose JSON per frame, from MoveNet.
#include <torch/torch.h>

#include <filesystem>

#include "commands.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/io/openpose.h"
#include "smplcap/keypoints/movenet.h"

namespace fs = std::filesystem;

namespace smplcap::cli {

void register_keypoints_commands(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "detect", "Video or image folder → 2D keypoints per frame with MoveNet (OpenPose JSON, COCO-18 layout)");
  struct Args {
    std::string input, out, models;
    bool no_track = false;
  };
  // The defaults live once, in keypoints::MoveNetOptions, DetectOptions and DetectVideoOptions:
  // the options below bind their fields, and CLI11 shows the defaults from there.
  auto net_options = std::make_shared<keypoints::MoveNetOptions>();
  auto video_options = std::make_shared<keypoints::DetectVideoOptions>();
  auto a = std::make_shared<Args>();
  auto person = std::make_shared<std::vector<double>>();
  auto no_search = std::make_shared<bool>(false);
  cmd->add_option("--person", *person, "the person to follow: a box around them in the first frame, pixels (top-left corner x, y, width, height); default: the largest person (docs/keypoints.md \"Which person\")")
      ->delimiter(',')
      ->expected(4)
      ->type_name("X,Y,W,H");
  cmd->add_flag("--no-search", *no_search,
                "take MoveNet's own pick in the whole frame (the letterbox) instead of searching for the largest person");
  cmd->add_option("VIDEO", a->input, "video file or folder of frame images")->required();
  cmd->add_option("--out", a->out, "output folder for <name>_<frame>_keypoints.json")->required();
  cmd->add_option("--variant", net_options->variant(), "MoveNet model: lightning (fast) or thunder (accurate)")
      ->capture_default_str();
  cmd->add_option("--models", a->models, "folder of movenet-*.json/.bin (default $SMPLCAP_MODELS or ~/.cache/smplcap/models)");
  cmd->add_option("--min-score", video_options->detect().min_score(), "keypoints scoring below this get confidence 0")
      ->capture_default_str();
  cmd->add_option("--max-frames", video_options->max_frames(), "stop after this many frames (0 = all)")->capture_default_str();
  cmd->add_flag("--no-track", a->no_track, "letterbox every frame instead of cropping around the previous frame's person");
  cmd->callback([a, net_options, video_options, person, no_search, &global]() {
    keypoints::MoveNet net(keypoints::MoveNetOptions(*net_options).models_dir(a->models));
    const auto det = keypoints::detect_video(
        net, a->input,
        keypoints::DetectVideoOptions(*video_options)
            .detect(keypoints::DetectOptions(video_options->detect()).track(!a->no_track).search(!*no_search).person(*person))
            .progress(!global.quiet));
    const std::string stem = fs::path(a->input).filename().empty() ? fs::path(a->input).parent_path().filename().string()
                                                                   : fs::path(a->input).stem().string();
    // One person per frame, the 19 keypoints in OpenPose's COCO-18 layout (head top has no joint there).
    const auto people = body::unmap_joints(det.keypoints, body::joint_map("coco18")).unsqueeze(1).unbind(0);
    const int64_t n = det.keypoints.size(0);
    fs::create_directories(a->out);
    io::write_openpose(a->out, std::vector<at::Tensor>(people.begin(), people.end()), stem);
    log_info("detect: wrote ", n, " OpenPose files to ", a->out, " (MoveNet ", net_options->variant(), ")");
  });
}

}  // namespace smplcap::cli
