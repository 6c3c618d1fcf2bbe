// SPDX-License-Identifier: BSD-3-Clause
// smplcap.render: the rasteriser and the overlay pictures (render/rasterizer.h, render/overlay.h).
#include <torch/types.h>

#include "bind.h"
#include "smplcap/core/error.h"
#include "smplcap/render/body_colors.h"
#include "smplcap/render/overlay.h"
#include "smplcap/render/plot.h"
#include "smplcap/render/rasterizer.h"

namespace smplcap::python {

void bind_render(py::module_& parent) {
  auto m = parent.def_submodule("render", "Mesh rasteriser, keypoint overlays and image files.");
  py::class_<render::PinholeCamera>(m, "PinholeCamera", "Pinhole intrinsics in pixels (OpenCV camera frame).")
      .def(py::init([](double fx, double fy, double cx, double cy, double near) {
             return render::PinholeCamera{fx, fy, cx, cy, near};
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("near") = 1e-3)
      .def_readwrite("fx", &render::PinholeCamera::fx)
      .def_readwrite("fy", &render::PinholeCamera::fy)
      .def_readwrite("cx", &render::PinholeCamera::cx)
      .def_readwrite("cy", &render::PinholeCamera::cy)
      .def("__repr__", [](const render::PinholeCamera& c) {
        return smplcap::str("PinholeCamera(fx=", c.fx, ", fy=", c.fy, ", cx=", c.cx, ", cy=", c.cy, ")");
      });
  m.def("project_points",
        [](py::object points, const render::PinholeCamera& cam) {
          return render::project_points(to_tensor(points, "points"), cam);
        },
        py::arg("points"), py::arg("camera"), "Camera-frame points [N, 3] → pixels [N, 2].");
  m.def(
      "render_mesh",
      [](py::object background, py::object vertices, py::object faces, py::object colors,
         const render::PinholeCamera& cam) {
        auto r = render::render_mesh(to_tensor(background, "background"), to_tensor(vertices, "vertices"),
                                     to_tensor(faces, "faces"), to_tensor(colors, "face_colors"), cam);
        return py::make_tuple(r.image, r.depth, r.face_index);
      },
      py::arg("background"), py::arg("vertices"), py::arg("faces"), py::arg("face_colors"), py::arg("camera"),
      "Z-buffered, shaded mesh over background [H, W, 3] uint8; vertices [V, 3] camera frame, faces [F, 3],\n"
      "face_colors [F, 3] in [0, 1]. Returns (image [H, W, 3] uint8, depth [H, W], face_index [H, W]).");
  m.def("part_colors",
        [](py::object weights, py::object faces) {
          return render::part_colors(to_tensor(weights, "weights"), to_tensor(faces, "faces"));
        },
        py::arg("weights"), py::arg("faces"), "Per-face colours [F, 3] from skinning weights [V, J].");
  m.def(
      "face_cue_colors",
      [](py::object colors, py::object rest_vertices, py::object faces, py::object weights, int64_t head_joint) {
        return render::face_cue_colors(to_tensor(colors, "colors"), to_tensor(rest_vertices, "rest_vertices"),
                                       to_tensor(faces, "faces"), to_tensor(weights, "weights"), head_joint);
      },
      py::arg("colors"), py::arg("rest_vertices"), py::arg("faces"), py::arg("weights"), py::arg("head_joint") = 15,
      "colors [F, 3] with a face cue on the head (hair behind and on top, eyes, brows and mouth in front) so its front\n"
      "and back differ (render/body_colors.h).");
  m.def(
      "body_colors",
      [](const py::object& model) { return render::body_colors(unwrap_native(model).cast<const body::SMPL&>()); },
      py::arg("model"), "part_colors of an SMPL model with its face cue: the colours of every synthetic render.");
  m.def(
      "draw_keypoints",
      [](py::object image, py::object keypoints, int thickness, double min_visibility) {
        render::KeypointStyle s;
        s.thickness(thickness);
        s.min_visibility(min_visibility);
        return render::draw_keypoints(to_tensor(image, "image"), to_tensor(keypoints, "keypoints"), s);
      },
      py::arg("image"), py::arg("keypoints"), py::arg("thickness") = 0, py::arg("min_visibility") = 0.1,
      "Keypoints [K, 2|3] (x, y[, visibility]) and LSP-14 bones drawn over image [H, W, 3] uint8 RGB (a copy): "
      "points green, bones light blue.");
  m.def(
      "render_body_view",
      [](py::object vertices, py::object faces, py::object weights, int size, int background) {
        return render::render_body_view(to_tensor(vertices, "vertices"), to_tensor(faces, "faces"),
                                        to_tensor(weights, "weights"), size, background);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("weights"), py::arg("size") = 512, py::arg("background") = 255,
      "A y-up body mesh [V, 3] seen from the front, framed to fill a [size, size, 3] uint8 RGB picture.");
  // Plots (render/plot.h).
  m.def(
      "plot_comparison",
      [](py::object x, py::object ours, py::object ref, const std::string& title, const std::string& ylabel, int w, int h) {
        return render::plot_comparison(to_tensor(x, "x"), to_tensor(ours, "ours"), to_tensor(ref, "reference"),
                                       render::PlotOptions().title(title).ylabel(ylabel).width(w).height(h));
      },
      py::arg("x"), py::arg("ours"), py::arg("reference"), py::arg("title") = "", py::arg("ylabel") = "", py::arg("width") = 960,
      py::arg("height") = 540, "The paper's comparison figure [H, W, 3] uint8 RGB.");
  m.def(
      "plot_curves",
      [](py::object x, const std::vector<py::object>& ys, std::vector<std::string> labels, const std::string& title,
         const std::string& ylabel, int w, int h) {
        std::vector<at::Tensor> t;
        for (const auto& y : ys) t.push_back(to_tensor(y, "ys"));
        return render::plot_curves(to_tensor(x, "x"), t, labels, render::PlotOptions().title(title).ylabel(ylabel).width(w).height(h));
      },
      py::arg("x"), py::arg("ys"), py::arg("labels") = std::vector<std::string>{}, py::arg("title") = "", py::arg("ylabel") = "",
      py::arg("width") = 960, py::arg("height") = 540, "Curves over x, one panel [H, W, 3] uint8 RGB.");
  m.def(
      "plot_series",
      [](const std::vector<std::tuple<std::string, std::vector<double>, std::vector<double>>>& series,
         const std::string& title, const std::string& xlabel, const std::string& ylabel, bool log_y, int w, int h) {
        std::vector<render::Series> s;
        for (const auto& [label, x, y] : series) s.push_back({label, x, y});
        return render::plot_series(s, render::PlotOptions().title(title).xlabel(xlabel).ylabel(ylabel).log_y(log_y).width(w).height(h));
      },
      py::arg("series"), py::arg("title") = "", py::arg("xlabel") = "step", py::arg("ylabel") = "", py::arg("log_y") = false,
      py::arg("width") = 900, py::arg("height") = 540,
      "Curves with their own x, [(label, x, y), ...], in one panel (as the training curves) -> [H, W, 3] uint8 RGB; "
      "log_y leaves out non-positive values; nothing finite gives a 'no data' panel.");
  m.def(
      "plot_stacked",
      [](py::object x, const std::vector<py::object>& ys, const std::vector<std::string>& titles, const std::string& xlabel,
         bool log_y, const std::vector<double>& marks, int w, int h) {
        std::vector<at::Tensor> t;
        for (const auto& y : ys) t.push_back(to_tensor(y, "ys"));
        return render::plot_stacked(to_tensor(x, "x"), t, titles,
                                    render::PlotOptions().xlabel(xlabel).log_y(log_y).marks(marks).width(w).height(h));
      },
      py::arg("x"), py::arg("ys"), py::arg("titles"), py::arg("xlabel") = "", py::arg("log_y") = false,
      py::arg("marks") = std::vector<double>{}, py::arg("width") = 900, py::arg("height") = 480,
      "One panel per curve over a shared x, stacked (as the refinement's loss plot) -> [H, W, 3] uint8 RGB; marks: "
      "x positions of vertical lines.");
}

}  // namespace smplcap::python
