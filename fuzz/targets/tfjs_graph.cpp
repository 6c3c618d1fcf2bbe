// SPDX-License-Identifier: BSD-3-Clause
// io::parse_tfjs_graph (a TF.js graph model: model.json and its weight shards), then every node's
// attributes as the MoveNet runner reads them. The input is one buffer: a 4-byte little-endian
// length n, then n bytes of model.json text, then the shards' bytes (fuzz_make_seeds writes seeds
// in this layout).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "smplcap/io/tfjs_graph.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const uint32_t declared = uint32_t(data[0]) | uint32_t(data[1]) << 8 | uint32_t(data[2]) << 16 | uint32_t(data[3]) << 24;
  const size_t n = declared < size - 4 ? declared : size - 4;
  const std::string text(reinterpret_cast<const char*>(data) + 4, n);
  const std::string weights(reinterpret_cast<const char*>(data) + 4 + n, size - 4 - n);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    const smplcap::io::TfjsGraph g = smplcap::io::parse_tfjs_graph(text, weights, "fuzz/model.json");
    int64_t elements = 0;
    for (const auto& [name, w] : g.weights) elements += w.numel();
    for (const auto& node : g.nodes) (void)node.find("T");
    (void)elements;
  });
  return 0;
}
