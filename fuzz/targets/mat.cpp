// SPDX-License-Identifier: BSD-3-Clause
// A MATLAB .mat file (io/mat.h on matio): every variable, walked through structs and cells the way
// the LSP / MPII / 3DHP loaders do (array(), scalar(), string(), field(), cell()).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/io/mat.h"

namespace {

void walk(const smplcap::io::MatValue& v, int depth) {
  if (!v.valid() || depth > 4) return;
  (void)v.dims();
  const int64_t n = v.numel();
  if (v.is_numeric()) {
    SMPLCAP_FUZZ_EXPECT_CLEAN((void)v.array());
    SMPLCAP_FUZZ_EXPECT_CLEAN((void)v.scalar());
  } else if (v.is_char()) {
    SMPLCAP_FUZZ_EXPECT_CLEAN((void)v.string());
  } else if (v.is_cell()) {
    for (int64_t i = 0; i < n && i < 8; ++i) SMPLCAP_FUZZ_EXPECT_CLEAN(walk(v.cell(i), depth + 1));
    SMPLCAP_FUZZ_EXPECT_CLEAN((void)v.cell(n));  // out of range: must throw, not read past
  } else if (v.is_struct()) {
    for (const char* name : {"joints", "annolist", "annorect", "x", "y", "a", "name"})
      SMPLCAP_FUZZ_EXPECT_CLEAN(walk(v.field(name), depth + 1));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = smplcap::fuzz::input_file(data, size, ".mat");
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    for (const auto& name : smplcap::io::mat_variable_names(path)) {
      SMPLCAP_FUZZ_EXPECT_CLEAN({
        auto var = smplcap::io::read_mat_variable(path, name);
        walk(var.value(), 0);
      });
    }
  });
  return 0;
}
