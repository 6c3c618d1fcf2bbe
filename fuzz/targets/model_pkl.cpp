// SPDX-License-Identifier: BSD-3-Clause
// io::read_array_dict on a .pkl model file (the path every SMPL/SMPL-X pickle takes).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/io/array_dict.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = smplcap::fuzz::input_file(data, size, ".pkl");
  SMPLCAP_FUZZ_EXPECT_CLEAN((void)smplcap::io::read_array_dict(path));
  return 0;
}
