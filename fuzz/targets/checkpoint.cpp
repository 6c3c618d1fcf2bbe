// SPDX-License-Identifier: BSD-3-Clause
// Weight and checkpoint files: nets::read_state_dict on a PyTorch .pth (zip + restricted pickle)
// and on a .npz, and nets::read_checkpoint_info on a smplcap checkpoint (libtorch's archive, then
// the metadata JSON). The first byte picks which.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/weights.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int which = data[0] % 3;
  static const char* const kExt[3] = {"_weights.pth", "_weights.npz", "_checkpoint.pt"};
  const std::string& path = smplcap::fuzz::input_file(data + 1, size - 1, kExt[which]);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    if (which < 2) {
      int64_t n = 0;
      for (const auto& [name, t] : smplcap::nets::read_state_dict(path)) n += t.numel();
      (void)n;
    } else {
      (void)smplcap::nets::read_checkpoint_info(path);
    }
  });
  return 0;
}
