// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// An opt-in caching CPU allocator for libtorch tensors.
///
/// glibc returns every block above 32 MiB to the kernel on free, so a loop that allocates the same
/// large tensors each iteration (an SMPL forward at batch 1024 writes 85 MB of vertices; a ResNet-50
/// training step allocates gigabytes of activations) pays the first-touch page faults again every
/// time. On the VMs this project is measured on a fresh 85 MB buffer costs 145–250 ms to fault in
/// against 2.5–5 ms to rewrite (docs/benchmarks.md). The caching allocator keeps freed blocks of at
/// least `min_block_bytes` (rounded up to 2 MiB, transparent huge pages requested) and hands them
/// out again, the way PyTorch's CUDA allocator does on GPUs. Smaller blocks go to libtorch's default
/// allocator, which glibc already caches.
///
/// It replaces libtorch's process-wide CPU allocator (c10::SetCPUAllocator), so it also serves
/// tensors made by other code in the process (PyTorch in the same Python interpreter included).
///
/// **Where the process's allocator is decided (the one place):** enable_caching_allocator_by_default(),
/// run once, at the process's first smplcap call that allocates large tensors: the constructors of
/// body::SMPL, nets::Hmr and keypoints::MoveNet call it, and the `smplcap` command line calls it at
/// start. It installs the caching allocator (the measured fast path, docs/benchmarks.md) unless
///   - the process decided already: set_caching_allocator(true / false) called before (C++; Python
///     `smplcap.set_caching_allocator(False)` is the opt-out function; the CLI's
///     `--no-caching-allocator` calls it),
///   - the environment says `SMPLCAP_CACHING_ALLOCATOR=0` (or off / false),
///   - or the process installed its own CPU allocator first (c10::SetCPUAllocator before the first
///     smplcap call): a user's allocator is never replaced.
/// allocator_decision() says which of these happened.
///
/// Example:
/// \code
///   smplcap::set_caching_allocator(true);          // cache up to 1/4 of physical memory
///   for (...) body.forward(in);                     // buffers are reused after the first call
///   smplcap::caching_allocator_stats().hits;        // how many allocations were served from the cache
///   smplcap::empty_cache();                         // give cached blocks back to the system
/// \endcode
#pragma once

#include <torch/arg.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace smplcap {

struct CachingAllocatorOptions {
  /// Upper bound on the bytes kept in the cache (free blocks); 0 = a quarter of physical memory.
  TORCH_ARG(std::size_t, max_cached_bytes) = 0;
  /// Blocks smaller than this go to libtorch's default allocator.
  TORCH_ARG(std::size_t, min_block_bytes) = std::size_t(1) << 20;
  /// Ask for transparent huge pages on new blocks (madvise; ignored where unsupported).
  TORCH_ARG(bool, huge_pages) = true;
};

struct CachingAllocatorStats {
  std::size_t cached_bytes = 0;     ///< free blocks held for reuse
  std::size_t in_use_bytes = 0;     ///< blocks handed out and not yet freed
  std::size_t peak_in_use_bytes = 0;
  std::uint64_t hits = 0;           ///< allocations served from the cache
  std::uint64_t misses = 0;         ///< allocations that needed new memory
};

/// Installs (true) or removes (false) the caching allocator as libtorch's CPU allocator. Removing it
/// frees the cached blocks; blocks still in use are freed when their tensors go.
void set_caching_allocator(bool enable, const CachingAllocatorOptions& options = {});
/// The default described above: turns the caching allocator on once per process, unless
/// set_caching_allocator() was called before or SMPLCAP_CACHING_ALLOCATOR=0 (or "off", "false").
/// Called by the body::SMPL, nets::Hmr and keypoints::MoveNet constructors; cheap after the first call.
void enable_caching_allocator_by_default();
/// Whether the caching allocator is libtorch's current CPU allocator.
bool caching_allocator_enabled();
/// What decided the process's CPU allocator, in words: "pending: ..." before the first smplcap model,
/// then "caching: the default, ...", "caching: set_caching_allocator(true)", "libtorch's:
/// set_caching_allocator(false)", "libtorch's: SMPLCAP_CACHING_ALLOCATOR is off" or "the process's
/// own: ...".
std::string allocator_decision();
/// Counters since the allocator was first enabled.
CachingAllocatorStats caching_allocator_stats();
/// Frees every cached (unused) block.
void empty_cache();

}  // namespace smplcap
