// SPDX-License-Identifier: BSD-3-Clause
// An HDF5 model file: io::read_array_dict on a .h5 file, then what the other readers ask of an
// H5File (keys, shapes, strings, attributes of the root and of each key).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/io/array_dict.h"
#include "smplcap/io/hdf5.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = smplcap::fuzz::input_file(data, size, ".h5");
  SMPLCAP_FUZZ_EXPECT_CLEAN((void)smplcap::io::read_array_dict(path));
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    smplcap::io::H5File f(path);
    for (const auto& name : f.attribute_names("/")) SMPLCAP_FUZZ_EXPECT_CLEAN((void)f.read_attribute("/", name));
    for (const auto& k : f.keys("/")) {
      SMPLCAP_FUZZ_EXPECT_CLEAN({
        if (f.is_group(k)) continue;
        (void)f.shape(k);
        if (f.is_string(k)) (void)f.read_strings(k);
        else (void)f.read(k);
        for (const auto& name : f.attribute_names(k)) SMPLCAP_FUZZ_EXPECT_CLEAN((void)f.read_attribute(k, name));
      });
    }
  });
  return 0;
}
