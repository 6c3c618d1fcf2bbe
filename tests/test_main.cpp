// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>

#include "smplcap/core/fs.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  smplcap::set_num_threads(0);
  return RUN_ALL_TESTS();
}
