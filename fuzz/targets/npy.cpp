// SPDX-License-Identifier: BSD-3-Clause
// io::parse_npy on bytes (what read_npy and every .npz member go through).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "smplcap/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    auto a = smplcap::io::parse_npy(bytes, "fuzz.npy");
    // Touch the data: a tensor whose storage is shorter than its shape says would show here.
    if (a.tensor.defined() && a.tensor.numel() > 0) (void)a.tensor.reshape({-1})[a.tensor.numel() - 1].item<double>();
    for (const auto& s : a.strings) (void)s.size();
  });
  return 0;
}
