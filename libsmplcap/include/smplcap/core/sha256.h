// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// SHA-256 (FIPS 180-4), for identifying data by content: e.g. the body model a capture result
/// was made with (body::SMPL::hash()). Not for security.
///
/// Example:
/// \code
///   smplcap::Sha256 h;
///   h.update(bytes.data(), bytes.size());
///   std::string hex = h.hex();   // 64 lowercase hex digits
///   smplcap::sha256_hex("abc", 3) == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
/// \endcode
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace smplcap {

/// Incremental SHA-256: update() any number of times, then hex() (once; it finishes the digest).
class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t size);
  /// The digest as 64 lowercase hex digits. Call once, after the last update().
  std::string hex();

 private:
  void block(const uint8_t* p);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buf_{};
  size_t used_ = 0;
  uint64_t bytes_ = 0;
};

/// SHA-256 of one buffer, as 64 lowercase hex digits.
std::string sha256_hex(const void* data, size_t size);

}  // namespace smplcap
