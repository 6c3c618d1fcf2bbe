// SPDX-License-Identifier: BSD-3-Clause
#include <torch/types.h>

#include <torch/csrc/autograd/python_variable.h>

#include "bind.h"
#include "smplcap/core/allocator.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/core/version.h"

namespace smplcap::python {

at::Tensor to_tensor(const py::handle& obj, const char* name) {
  if (obj.is_none()) return at::Tensor();
  if (THPVariable_Check(obj.ptr())) return THPVariable_Unpack(obj.ptr());
  try {
    py::object torch = py::module_::import("torch");
    py::object np = py::module_::import("numpy");
    py::object arr = np.attr("asarray")(obj);
    py::object t = torch.attr("from_numpy")(np.attr("ascontiguousarray")(arr));
    return THPVariable_Unpack(t.ptr());
  } catch (py::error_already_set& e) {
    throw ConfigError(str(name, ": expected a torch tensor or an array-like of numbers, got ",
                          std::string(py::str(obj.get_type().attr("__name__")))));
  }
}

void bind_core(py::module_& m) {
  m.def("version", &smplcap::version, "The library version string.");
  m.def("set_num_threads", &smplcap::set_num_threads, py::arg("n") = 0,
        "Sets libtorch's intra-op thread count (n <= 0: OMP_NUM_THREADS when set, else all cores). Debian's "
        "libtorch defaults to 1.");
  m.def("default_num_threads", &smplcap::default_num_threads,
        "The count set_num_threads(0) uses: OMP_NUM_THREADS's first entry when positive, else all cores.");
  m.def("num_threads", &smplcap::num_threads, "libtorch's current intra-op thread count.");

  m.def(
      "set_caching_allocator",
      [](bool enable, std::size_t max_cached_mb, std::size_t min_block_kb, bool huge_pages) {
        CachingAllocatorOptions o;
        o.max_cached_bytes(max_cached_mb << 20);
        o.min_block_bytes(min_block_kb << 10);
        o.huge_pages(huge_pages);
        smplcap::set_caching_allocator(enable, o);
      },
      py::arg("enable") = true, py::arg("max_cached_mb") = 0, py::arg("min_block_kb") = 1024,
      py::arg("huge_pages") = true,
      "Installs (or removes) smplcap's caching CPU allocator as libtorch's process-wide CPU allocator:\n"
      "freed blocks of at least min_block_kb are kept (up to max_cached_mb; 0 = a quarter of RAM) and\n"
      "reused, so repeated large batches do not page-fault their buffers in again. It serves every\n"
      "torch CPU tensor in the process, PyTorch's own included.");
  m.def("caching_allocator_enabled", &smplcap::caching_allocator_enabled,
        "Whether smplcap's caching allocator is libtorch's current CPU allocator.");
  m.def("allocator_decision", &smplcap::allocator_decision,
        "What decided the process's CPU allocator, in words. The first smplcap body model, generator or\n"
        "MoveNet model installs the caching allocator unless set_caching_allocator(False) was called first\n"
        "(the opt-out), SMPLCAP_CACHING_ALLOCATOR=0 is set, or the process installed its own CPU allocator\n"
        "before (never replaced). 'pending: ...' before then.");
  m.def(
      "caching_allocator_stats",
      []() {
        auto s = smplcap::caching_allocator_stats();
        py::dict d;
        d["cached_bytes"] = s.cached_bytes;
        d["in_use_bytes"] = s.in_use_bytes;
        d["peak_in_use_bytes"] = s.peak_in_use_bytes;
        d["hits"] = s.hits;
        d["misses"] = s.misses;
        return d;
      },
      "Counters of the caching allocator: cached_bytes, in_use_bytes, peak_in_use_bytes, hits, misses.");
  m.def("empty_cache", &smplcap::empty_cache, "Frees every block the caching allocator holds unused.");

  py::enum_<LogLevel>(m, "LogLevel")
      .value("debug", LogLevel::Debug)
      .value("info", LogLevel::Info)
      .value("warning", LogLevel::Warning)
      .value("error", LogLevel::Error)
      .value("off", LogLevel::Off);
  m.def("set_log_level", &smplcap::set_log_level, py::arg("level"));
  m.def(
      "set_log_sink",
      [](py::object fn) {
        if (fn.is_none()) {
          smplcap::set_log_sink(nullptr);
          return;
        }
        // Keep a reference; call back under the GIL (log may be called from C++ worker threads).
        auto holder = std::make_shared<py::object>(fn);
        smplcap::set_log_sink([holder](LogLevel level, const std::string& msg) {
          py::gil_scoped_acquire gil;
          try {
            (*holder)(level, msg);
          } catch (py::error_already_set&) {
          }
        });
      },
      py::arg("sink"),
      "Routes library log messages to `sink(level, message)`; None restores stderr.");
}

}  // namespace smplcap::python
