// SPDX-License-Identifier: BSD-3-Clause
// io::read_npz (libzip, then parse_npy per member) and read_array_dict on the same .npz file.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/io/array_dict.h"
#include "smplcap/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = smplcap::fuzz::input_file(data, size, ".npz");
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    for (auto& [k, a] : smplcap::io::read_npz(path))
      if (a.tensor.defined() && a.tensor.nbytes() > 0)
        (void)*(static_cast<volatile const char*>(a.tensor.data_ptr()) + a.tensor.nbytes() - 1);
  });
  SMPLCAP_FUZZ_EXPECT_CLEAN((void)smplcap::io::read_array_dict(path));
  return 0;
}
