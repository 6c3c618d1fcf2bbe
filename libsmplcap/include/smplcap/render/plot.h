// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Line plots drawn with OpenCV (cv::line, cv::putText) into images [H, W, 3] uint8 RGB, for the
/// motion outputs: curves over time, per-joint trajectories, and the paper's comparison figure
/// (Section 3: our curve, the reference curve and their absolute difference, with max / mean /
/// variance printed on the picture).
///
/// Example:
/// \code
///   auto img = smplcap::render::plot_comparison(t, ours, ref, smplcap::render::PlotOptions().title("right wrist height").ylabel("cm"));
///   smplcap::io::write_image("wrist.png", img);
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <string>
#include <vector>

namespace smplcap::render {

struct PlotOptions {
  TORCH_ARG(int, width) = 960;
  TORCH_ARG(int, height) = 540;
  TORCH_ARG(std::string, title) = "";
  TORCH_ARG(std::string, xlabel) = "time (s)";
  TORCH_ARG(std::string, ylabel) = "";
  /// log10 y axis: non-positive values are left out; tick labels are the values.
  TORCH_ARG(bool, log_y) = false;
  /// x positions of thin vertical marker lines (e.g. the refinement's window boundaries).
  TORCH_ARG(std::vector<double>, marks) = {};
};

/// One curve with its own x, for plot_series.
struct Series {
  std::string label;
  std::vector<double> x, y;  ///< the same length; non-finite points are gaps
};

/// Curves `ys` (each [T]) over `x` [T] in one panel with a legend of `labels`; axes with ticks.
/// Returns [height, width, 3] uint8 RGB. ConfigError when shapes disagree or nothing is finite.
at::Tensor plot_curves(const at::Tensor& x, const std::vector<at::Tensor>& ys, const std::vector<std::string>& labels,
                       const PlotOptions& options = {});

/// The paper's comparison figure: top panel our curve and the reference curve, bottom panel
/// |ours − reference| with "max … mean … var …" printed. `x`, `ours`, `reference` [T].
at::Tensor plot_comparison(const at::Tensor& x, const at::Tensor& ours, const at::Tensor& reference,
                           const PlotOptions& options = {});

/// Curves sampled at different x in one panel (training losses logged every step and validation
/// errors every epoch), legend from the labels. With nothing finite to draw (a run's first step) the
/// panel says "no data" instead of failing. Returns [height, width, 3] uint8 RGB.
at::Tensor plot_series(const std::vector<Series>& series, const PlotOptions& options = {});

/// One panel per curve of `ys` (each [T]) over the shared `x` [T], stacked top to bottom in
/// options.height(), each with its title (`titles`, one per curve); log_y and marks apply to every
/// panel, and a panel without finite values says "no data". Returns [height, width, 3] uint8 RGB.
at::Tensor plot_stacked(const at::Tensor& x, const std::vector<at::Tensor>& ys, const std::vector<std::string>& titles,
                        const PlotOptions& options = {});

/// Per-joint trajectories: three stacked panels (x, y, z coordinates over time) of `positions`
/// [T, J, 3] for the joints `joints` (indices), labelled with `names` [J].
at::Tensor plot_trajectories(const at::Tensor& t, const at::Tensor& positions, const std::vector<int64_t>& joints,
                             const std::vector<std::string>& names, const PlotOptions& options = {});

}  // namespace smplcap::render
