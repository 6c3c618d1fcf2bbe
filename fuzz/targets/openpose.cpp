// SPDX-License-Identifier: BSD-3-Clause
// io::read_openpose_file (OpenPose JSON, BODY_25 or COCO-18), then the conversion, the boxes and the
// tracking the video pipeline applies to it.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/camera/crop.h"
#include "smplcap/io/openpose.h"
#include "smplcap/video/track.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = smplcap::fuzz::input_file(data, size, "_000000000000_keypoints.json");
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    at::Tensor people = smplcap::io::read_openpose_file(path);
    if (people.defined() && people.size(0) > 0) {
      at::Tensor kp = smplcap::body::map_joints(people, smplcap::body::joint_map(smplcap::io::openpose_layout(people)));
      (void)smplcap::camera::keypoint_boxes(kp);
      (void)smplcap::video::track_person({kp});
    }
  });
  return 0;
}
