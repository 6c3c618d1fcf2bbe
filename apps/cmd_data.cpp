// SPDX-License-Identifier: BSD-3-Clause
// Data subcommands: make-synthetic-data, data-info.
#include <iostream>
#include <memory>

#include "commands.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"

namespace smplcap::cli {

void register_data_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto opts = std::make_shared<data::SyntheticDataOptions>();
    auto model = std::make_shared<std::string>("synthetic");
    auto out = std::make_shared<std::string>();
    auto* cmd = app.add_subcommand("make-synthetic-data",
                                   "Render posed bodies into JPEGs with labels in a real dataset's format");
    cmd->add_option("--model", *model, "SMPL model file (.pkl/.npz/.h5), or 'synthetic' for the built-in stand-in")
        ->capture_default_str();
    cmd->add_option("--out", *out, "output folder")->required();
    cmd->add_option("--format", opts->format(), "lsp, lsp_ext, mpii, coco, h36m, mocap, video or ipi")
        ->capture_default_str();
    cmd->add_option("--count", opts->count(), "samples (frames per camera and sequence for video and ipi)")
        ->capture_default_str();
    cmd->add_option("--sequences", opts->sequences(), "ipi: sequences, one subject each")->capture_default_str();
    cmd->add_option("--seed", opts->seed(), "random seed")->capture_default_str();
    cmd->add_option("--width", opts->width(), "image width (px)")->capture_default_str();
    cmd->add_option("--height", opts->height(), "image height (px)")->capture_default_str();
    cmd->add_option("--focal", opts->focal(), "focal length (px)")->capture_default_str();
    cmd->add_option("--keypoint-noise", opts->keypoint_noise(),
                    "video: Gaussian noise (px) on the OpenPose keypoints written beside the frames")
        ->capture_default_str();
    cmd->add_option("--keypoint-drop", opts->keypoint_drop(), "video: fraction of the visible keypoints dropped")
        ->capture_default_str();
    cmd->add_option("--keypoint-swap", opts->keypoint_swap(), "video: fraction of the frames with left/right swapped")
        ->capture_default_str();
    cmd->add_option("--motion", opts->motion(), "ipi: random, arm_raise (the paper's Section 3 task) or arm_raise_fast")
        ->capture_default_str();
    cmd->add_option("--subject-offset-x", opts->subject_offset_x(),
                    "ipi: subject moved from the centre point along its left (m; the paper's position task: 0.5)")
        ->capture_default_str();
    cmd->add_option("--subject-offset-z", opts->subject_offset_z(),
                    "ipi: subject moved from the centre point towards camera 0 (m)")
        ->capture_default_str();
    cmd->add_option("--subject-yaw", opts->subject_yaw_deg(), "ipi: subject turned about the vertical (degrees; 90 = facing its left)")
        ->capture_default_str();
    cmd->add_option("--camera-separation", opts->camera_separation_deg(), "ipi: angle between the two cameras (degrees)")
        ->capture_default_str();
    cmd->add_option("--camera-tilt", opts->camera_tilt_deg(), "ipi: camera 1 pitched down by this (degrees)")
        ->capture_default_str();
    cmd->add_flag("--floor", opts->floor(), "ipi: render a tiled floor");
    cmd->callback([opts, model, out]() {
      body::SMPL smpl = body::load_body_model(*model == "SMPL" || model->empty() ? "synthetic" : *model);
      std::cout << data::make_synthetic_data(smpl, *out, *opts) << std::endl;
    });
  }
  {
    auto path = std::make_shared<std::string>();
    auto format = std::make_shared<std::string>("auto");
    auto* cmd = app.add_subcommand("data-info", "Read a dataset's annotations and print counts");
    cmd->add_option("PATH", *path, "annotation file or dataset root")->required();
    cmd->add_option("--format", *format, "lsp, mpii, mpii_mat, coco, spin, h36m, 3dhp, ipi or auto")
        ->capture_default_str();
    cmd->callback([path, format]() {
      data::Annotations a = data::read_annotations(*path, *format);
      std::cout << a.dataset << ": " << a.size() << " samples from " << a.source << "\n"
                << "  with 2D " << a.has_2d.sum().item<int64_t>() << ", 3D " << a.has_3d.sum().item<int64_t>()
                << ", SMPL " << a.has_smpl.sum().item<int64_t>() << ", height " << a.has_height.sum().item<int64_t>()
                << "\n  visible keypoints " << a.keypoints2d.select(-1, 2).sum().item<double>() << std::endl;
    });
  }
}

}  // namespace smplcap::cli
