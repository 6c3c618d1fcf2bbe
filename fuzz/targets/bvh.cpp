// SPDX-License-Identifier: BSD-3-Clause
// io::parse_bvh (what read_bvh runs on the file's text), then forward kinematics of the result.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/io/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    smplcap::io::Bvh bvh = smplcap::io::parse_bvh(text, "fuzz.bvh");
    if (bvh.num_frames <= 64 && bvh.joints.size() <= 256) {
      (void)smplcap::body::bvh_global_positions(bvh);
      (void)smplcap::body::bvh_end_site_positions(bvh);
      (void)smplcap::io::format_bvh(bvh);
    }
  });
  return 0;
}
