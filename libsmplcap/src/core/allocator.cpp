// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/core/allocator.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <c10/util/Exception.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <unordered_map>

namespace smplcap {
namespace {

constexpr std::size_t kPage = std::size_t(2) << 20;  // 2 MiB: the x86-64 huge page

std::size_t default_max_cached() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return std::size_t(4) << 30;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) / 4;
}

class CachingCpuAllocator final : public c10::Allocator {
 public:
  c10::DataPtr allocate(std::size_t n) const override {
    if (n < min_block_) return c10::GetDefaultCPUAllocator()->allocate(n);
    const std::size_t size = (n + kPage - 1) / kPage * kPage;
    void* p = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // Best fit among the free blocks, wasting at most an eighth (or one huge page).
      auto it = free_.lower_bound(size);
      if (it != free_.end() && it->first <= size + std::max(kPage, size / 8)) {
        p = it->second;
        used_[p] = it->first;
        stats_.cached_bytes -= it->first;
        stats_.in_use_bytes += it->first;
        free_.erase(it);
        ++stats_.hits;
      }
    }
    if (!p) p = fresh(size);
    return {p, p, &CachingCpuAllocator::deleter, c10::Device(c10::DeviceType::CPU)};
  }

  c10::DeleterFnPtr raw_deleter() const override { return &CachingCpuAllocator::deleter; }

  static CachingCpuAllocator& instance() {
    // Leaked on purpose: tensors may be freed during static destruction, after any static object.
    static CachingCpuAllocator* a = new CachingCpuAllocator();
    return *a;
  }

  void configure(const CachingAllocatorOptions& o, bool caching) {
    std::lock_guard<std::mutex> lock(mutex_);
    max_cached_ = o.max_cached_bytes() ? o.max_cached_bytes() : default_max_cached();
    min_block_ = std::max<std::size_t>(o.min_block_bytes(), 1);
    huge_pages_ = o.huge_pages();
    caching_ = caching;
  }

  void release_cached() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [size, p] : free_) std::free(p);
    free_.clear();
    stats_.cached_bytes = 0;
  }

  CachingAllocatorStats stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
  }

 private:
  void* fresh(std::size_t size) const {
    void* p = nullptr;
    if (posix_memalign(&p, kPage, size) != 0) {
      // Out of memory: give the cache back and try once more.
      const_cast<CachingCpuAllocator*>(this)->release_cached();
      p = nullptr;
      TORCH_CHECK(posix_memalign(&p, kPage, size) == 0, "smplcap caching allocator: out of memory allocating ",
                  size, " bytes");
    }
    if (huge_pages_) madvise(p, size, MADV_HUGEPAGE);  // best effort
    std::lock_guard<std::mutex> lock(mutex_);
    used_[p] = size;
    stats_.in_use_bytes += size;
    stats_.peak_in_use_bytes = std::max(stats_.peak_in_use_bytes, stats_.in_use_bytes);
    ++stats_.misses;
    return p;
  }

  static void deleter(void* p) {
    if (!p) return;
    auto& a = instance();
    std::lock_guard<std::mutex> lock(a.mutex_);
    auto it = a.used_.find(p);
    if (it == a.used_.end()) {  // not ours (cannot happen through DataPtr; be safe with raw frees)
      std::free(p);
      return;
    }
    const std::size_t size = it->second;
    a.used_.erase(it);
    a.stats_.in_use_bytes -= size;
    if (a.caching_ && a.stats_.cached_bytes + size <= a.max_cached_) {
      a.free_.emplace(size, p);
      a.stats_.cached_bytes += size;
    } else {
      std::free(p);
    }
  }

  mutable std::mutex mutex_;
  mutable std::multimap<std::size_t, void*> free_;
  mutable std::unordered_map<void*, std::size_t> used_;
  mutable CachingAllocatorStats stats_;
  std::size_t max_cached_ = default_max_cached();
  std::atomic<std::size_t> min_block_{std::size_t(1) << 20};
  std::atomic<bool> huge_pages_{true};
  bool caching_ = true;
};

// Above the default allocator's registration priority (0), so ours wins and can be swapped back.
constexpr uint8_t kPriority = 1;

}  // namespace

namespace {
std::atomic<bool> g_allocator_decided{false};  // set_caching_allocator() or the default has run
std::atomic<const char*> g_decision{"pending: no smplcap model or network built yet"};

bool env_says_off() {
  const char* env = std::getenv("SMPLCAP_CACHING_ALLOCATOR");
  if (!env) return false;
  const std::string v(env);
  return v == "0" || v == "off" || v == "false" || v == "OFF" || v == "FALSE";
}
}  // namespace

void set_caching_allocator(bool enable, const CachingAllocatorOptions& options) {
  g_allocator_decided.store(true);
  g_decision.store(enable ? "caching: set_caching_allocator(true)" : "libtorch's: set_caching_allocator(false)");
  auto& a = CachingCpuAllocator::instance();
  a.configure(options, enable);
  if (enable) {
    c10::SetCPUAllocator(&a, kPriority);
  } else {
    if (c10::GetCPUAllocator() == &a) c10::SetCPUAllocator(c10::GetDefaultCPUAllocator(), kPriority);
    a.release_cached();
  }
}

void enable_caching_allocator_by_default() {
  if (g_allocator_decided.load(std::memory_order_relaxed) || g_allocator_decided.exchange(true)) return;
  if (env_says_off()) {
    g_decision.store("libtorch's: SMPLCAP_CACHING_ALLOCATOR is off");
    return;
  }
  // The process chose its own CPU allocator before its first smplcap call (c10::SetCPUAllocator, at
  // any priority): it stays.
  if (c10::GetCPUAllocator() != c10::GetDefaultCPUAllocator() &&
      c10::GetCPUAllocator() != &CachingCpuAllocator::instance()) {
    g_decision.store("the process's own: another CPU allocator was installed before the first smplcap call");
    return;
  }
  set_caching_allocator(true);
  g_decision.store("caching: the default, at the first smplcap model or network");
}

std::string allocator_decision() { return g_decision.load(); }

bool caching_allocator_enabled() { return c10::GetCPUAllocator() == &CachingCpuAllocator::instance(); }

CachingAllocatorStats caching_allocator_stats() { return CachingCpuAllocator::instance().stats(); }

void empty_cache() { CachingCpuAllocator::instance().release_cached(); }

}  // namespace smplcap
