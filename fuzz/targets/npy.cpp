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
    // Touch the last byte: a tensor whose storage is shorter than its shape says shows here.
    if (a.tensor.defined() && a.tensor.nbytes() > 0)
      (void)*(static_cast<volatile const char*>(a.tensor.data_ptr()) + a.tensor.nbytes() - 1);
    for (const auto& s : a.strings) (void)s.size();
  });
  return 0;
}
