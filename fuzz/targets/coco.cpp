// SPDX-License-Identifier: BSD-3-Clause
// data::read_coco (COCO person keypoints JSON) with and without a minimum keypoint count, then the
// shape checks every reader's result passes (Annotations::validate) and one sample's views.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/data/readers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = smplcap::fuzz::input_file(data, size, "_person_keypoints.json");
  for (int min_keypoints : {0, 3}) {
    SMPLCAP_FUZZ_EXPECT_CLEAN({
      smplcap::data::ReaderOptions o;
      o.skip_bad(min_keypoints > 0);
      const auto ann = smplcap::data::read_coco(path, o, min_keypoints);
      ann.validate();
      if (ann.size() > 0) (void)ann.at(-1);
    });
  }
  return 0;
}
