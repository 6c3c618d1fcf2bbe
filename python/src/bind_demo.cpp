// SPDX-License-Identifier: BSD-3-Clause
// smplcap.demo: the demo and the paper's experiments (smplcap/demo/demo.h, reproduce.h), the same
// runs as `smplcap demo` and `smplcap reproduce`.
#include <torch/types.h>

#include "bind.h"
#include "smplcap/demo/body_demo.h"
#include "smplcap/demo/demo.h"
#include "smplcap/demo/reproduce.h"

namespace smplcap::python {

namespace {
demo::PipelineOptions pipeline(const std::string& checkpoint, const std::string& cache_dir, int64_t train_steps,
                               const std::string& detector, const std::string& models_dir, int64_t iterations, double lr) {
  return demo::PipelineOptions()
      .checkpoint(checkpoint)
      .cache_dir(cache_dir)
      .train_steps(train_steps)
      .detector(detector)
      .models_dir(models_dir)
      .iterations(iterations)
      .lr(lr);
}

// The report as a dict: its JSON (errors.json / results.json), parsed after the GIL is back.
py::dict report_dict(const std::string& json, const char* text_key, const std::string& text) {
  py::dict d = py::module_::import("json").attr("loads")(json);
  d[text_key] = text;
  return d;
}
}  // namespace

void bind_demo(py::module_& parent) {
  auto m = parent.def_submodule(
      "demo", "The paper's method end to end on rendered clips (smplcap demo) and its experiments (smplcap reproduce).");
  m.def("cache_dir", &demo::cache_dir, "The demo generator's cache: $SMPLCAP_CACHE/demo, else ~/.cache/smplcap/demo.");
  m.def("reproduce_tasks", &demo::reproduce_tasks, "The task names of run_reproduce, in their order.");
  m.def("body_demo_pose", &demo::body_demo_pose, "The body demo's pose: [1, 24, 3] axis-angle (radians), float64.");
  m.def(
      "run_body_demo",
      [](const py::object& model, const py::object& out) {
        demo::BodyDemoOptions o;
        if (!model.is_none()) o.model(path_arg(model, "model"));
        o.out(path_arg(out, "out"));
        demo::BodyDemoReport r;
        {
          py::gil_scoped_release release;
          r = demo::run_body_demo(o);
        }
        py::dict d;
        d["model"] = fs_str(r.model);
        d["height_m"] = r.height_m;
        d["num_vertices"] = r.num_vertices;
        d["joints"] = r.joints;
        d["files"] = fs_str_list(r.files);
        return d;
      },
      py::arg("model") = py::none(), py::arg("out") = "demo_out",
      "`smplcap body-demo`: the model (default: the synthetic one, written to out/) in its rest pose and in\n"
      "body_demo_pose(): rest.obj, posed.obj, posed_joints.json, posed.png. Returns dict(model, height_m,\n"
      "num_vertices, joints [24, 3], files).");
  m.def(
      "run_demo",
      [](const std::string& out, bool quick, int64_t frames, const std::string& checkpoint, const std::string& cache_dir,
         int64_t train_steps, const std::string& detector, const std::string& models_dir, int64_t iterations, double lr,
         bool overlay, bool progress) {
        demo::DemoOptions o;
        o.out(out).quick(quick).frames(frames).overlay(overlay).progress(progress);
        o.pipeline(pipeline(checkpoint, cache_dir, train_steps, detector, models_dir, iterations, lr));
        demo::DemoReport r;
        {
          py::gil_scoped_release nogil;
          r = demo::run_demo(o);
        }
        return report_dict(r.to_json(), "text", r.to_text());
      },
      py::arg("out") = "demo_out", py::arg("quick") = false, py::arg("frames") = 0, py::arg("checkpoint") = "",
      py::arg("cache_dir") = "", py::arg("train_steps") = 0, py::arg("detector") = "lightning", py::arg("models_dir") = "",
      py::arg("iterations") = 0, py::arg("lr") = 1e-2, py::arg("overlay") = true, py::arg("progress") = true,
      "The demo (smplcap demo; docs/demo.md): a rendered two-camera arm-raise clip, MoveNet 2D keypoints, the\n"
      "single-frame generator, refinement with the height and fusion, written under `out`. Returns errors.json's\n"
      "content as a dict, with the printed table under 'text'.");
  m.def(
      "run_reproduce",
      [](const std::string& out, bool quick, int64_t frames, const std::vector<std::string>& tasks, bool ablation,
         const std::string& checkpoint, const std::string& cache_dir, int64_t train_steps, const std::string& detector,
         const std::string& models_dir, int64_t iterations, double lr, bool keep_clips, bool progress) {
        demo::ReproduceOptions o;
        o.out(out).quick(quick).frames(frames).tasks(tasks).ablation(ablation).keep_clips(keep_clips).progress(progress);
        o.pipeline(pipeline(checkpoint, cache_dir, train_steps, detector, models_dir, iterations, lr));
        demo::ReproduceReport r;
        {
          py::gil_scoped_release nogil;
          r = demo::run_reproduce(o);
        }
        return report_dict(r.to_json(), "markdown", r.to_markdown());
      },
      py::arg("out") = "reproduce_out", py::arg("quick") = false, py::arg("frames") = 0,
      py::arg("tasks") = std::vector<std::string>{}, py::arg("ablation") = true, py::arg("checkpoint") = "",
      py::arg("cache_dir") = "", py::arg("train_steps") = 0, py::arg("detector") = "lightning", py::arg("models_dir") = "",
      py::arg("iterations") = 0, py::arg("lr") = 1e-2, py::arg("keep_clips") = false, py::arg("progress") = true,
      "The paper's experiments (smplcap reproduce; docs/reproduction.md) on rendered clips with ground truth,\n"
      "written under `out`. Returns results.json's content as a dict, with tables.md under 'markdown'.");
}

}  // namespace smplcap::python
