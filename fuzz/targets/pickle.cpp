// SPDX-License-Identifier: BSD-3-Clause
// The restricted unpickler on bytes (io::unpickle), then what read_array_dict does with a model
// pickle: every value of a top-level dict through pyvalue_to_tensor (ndarrays, chumpy, scipy sparse).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "smplcap/io/pickle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    auto root = smplcap::io::unpickle(bytes, "fuzz.pkl");
    (void)smplcap::io::describe(root);
    if (root->is(smplcap::io::PyKind::Dict)) {
      for (const auto& [k, v] : root->entries) {
        SMPLCAP_FUZZ_EXPECT_CLEAN((void)smplcap::io::pyvalue_to_tensor(v, "fuzz.pkl: value"));
        if (smplcap::io::is_sparse_matrix(v)) SMPLCAP_FUZZ_EXPECT_CLEAN((void)smplcap::io::sparse_to_dense(v, "fuzz.pkl"));
      }
    } else {
      (void)smplcap::io::pyvalue_to_tensor(root, "fuzz.pkl");
    }
  });
  return 0;
}
