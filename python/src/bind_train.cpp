// SPDX-License-Identifier: BSD-3-Clause
// smplcap._smplcap.train: the C++ trainer (smplcap::train) — the same code `smplcap train` runs.
#include <torch/types.h>

#include "bind.h"
#include "smplcap/train/config.h"
#include "smplcap/train/trainer.h"

namespace smplcap::python {

namespace {
using namespace smplcap::train;

py::dict summary_dict(const TrainSummary& s) {
  py::dict d;
  d["run_dir"] = fs_str(s.run_dir);
  d["steps"] = s.steps;
  d["epoch"] = s.epoch;
  d["finished"] = s.finished;
  d["images_per_s"] = s.images_per_s;
  d["last_train"] = s.last_train;
  d["last_val"] = s.last_val;
  d["baseline_val"] = s.baseline_val;
  return d;
}
}  // namespace

void bind_train(py::module_& m) {
  auto t = m.def_submodule("train", "The trainer (C++ smplcap::train); use smplcap.train() / smplcap.evaluate().");
  t.def("config_keys", &config_keys, "Every valid dotted config key.");
  t.def(
      "resolve_config",
      [](const std::string& text, const std::vector<std::string>& overrides, const std::string& source) {
        return config_to_yaml(parse_config(text, overrides, source));
      },
      py::arg("text"), py::arg("overrides") = std::vector<std::string>{}, py::arg("source") = "<config>",
      "Parses YAML (or JSON) config text with overrides and returns the resolved config as YAML; "
      "ConfigError naming the key on any problem.");
  t.def(
      "train_text",
      [](const std::string& text, const std::vector<std::string>& overrides, const std::string& source) {
        TrainConfig c = parse_config(text, overrides, source);
        TrainSummary s;
        {
          py::gil_scoped_release nogil;
          s = smplcap::train::train(c);
        }
        return summary_dict(s);
      },
      py::arg("text"), py::arg("overrides") = std::vector<std::string>{}, py::arg("source") = "<config>");
  t.def(
      "train_file",
      [](const std::string& path, const std::vector<std::string>& overrides) {
        TrainConfig c = load_config(path, overrides);
        TrainSummary s;
        {
          py::gil_scoped_release nogil;
          s = smplcap::train::train(c);
        }
        return summary_dict(s);
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::string>{});
  t.def(
      "resume",
      [](const std::string& run_dir, const std::vector<std::string>& overrides) {
        auto trainer = Trainer::resume(run_dir, overrides);
        TrainSummary s;
        {
          py::gil_scoped_release nogil;
          s = trainer->fit();
        }
        return summary_dict(s);
      },
      py::arg("run_dir"), py::arg("overrides") = std::vector<std::string>{});
  t.def(
      "evaluate_file",
      [](const std::string& checkpoint, const std::string& config_path, const std::vector<std::string>& overrides) {
        TrainConfig c = load_config(config_path, overrides);
        py::gil_scoped_release nogil;
        return evaluate(checkpoint, c);
      },
      py::arg("checkpoint"), py::arg("config"), py::arg("overrides") = std::vector<std::string>{});
  t.def(
      "evaluate_text",
      [](const std::string& checkpoint, const std::string& text, const std::vector<std::string>& overrides) {
        TrainConfig c = parse_config(text, overrides);
        py::gil_scoped_release nogil;
        return evaluate(checkpoint, c);
      },
      py::arg("checkpoint"), py::arg("text"), py::arg("overrides") = std::vector<std::string>{});
}

}  // namespace smplcap::python
