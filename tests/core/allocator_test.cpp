// SPDX-License-Identifier: BSD-3-Clause
// The caching CPU allocator: blocks are reused after a free, small blocks bypass it, it can be
// switched off again, and tensors computed through it hold the same values.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <c10/core/CPUAllocator.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/allocator.h"

using namespace smplcap;

namespace {
struct CachingOn {
  CachingOn() { set_caching_allocator(true); }
  ~CachingOn() { set_caching_allocator(false); }
};
}  // namespace

TEST(CachingAllocator, ReusesAFreedBlock) {
  CachingOn on;
  ASSERT_TRUE(caching_allocator_enabled());
  const auto before = caching_allocator_stats();
  void* first = nullptr;
  {
    auto t = torch::empty({3 << 20}, torch::kFloat);  // 12 MiB
    first = t.data_ptr();
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(first) % (2u << 20), 0u) << "blocks are huge-page aligned";
    EXPECT_GE(caching_allocator_stats().in_use_bytes, before.in_use_bytes + (12u << 20));
  }
  EXPECT_GE(caching_allocator_stats().cached_bytes, 12u << 20);
  auto again = torch::empty({3 << 20}, torch::kFloat);
  EXPECT_EQ(again.data_ptr(), first);
  const auto after = caching_allocator_stats();
  EXPECT_EQ(after.hits, before.hits + 1);
  EXPECT_EQ(after.misses, before.misses + 1);
}

TEST(CachingAllocator, SmallBlocksAndPoorFitsAreNotServedFromTheCache) {
  CachingOn on;
  empty_cache();
  const auto before = caching_allocator_stats();
  { auto small = torch::empty({1000}, torch::kFloat); }
  EXPECT_EQ(caching_allocator_stats().misses, before.misses);  // went to the default allocator
  void* big = nullptr;
  {
    auto t = torch::empty({16 << 20}, torch::kByte);  // 16 MiB
    big = t.data_ptr();
  }
  // A 4 MiB request must not take the cached 16 MiB block (more than 1/8 wasted).
  auto t4 = torch::empty({4 << 20}, torch::kByte);
  EXPECT_NE(t4.data_ptr(), big);
  EXPECT_EQ(caching_allocator_stats().hits, before.hits);
}

TEST(CachingAllocator, SwitchingOffRestoresTheDefaultAndKeepsLiveTensorsValid) {
  at::Tensor live;
  {
    CachingOn on;
    live = torch::arange(1 << 20, torch::kFloat);  // allocated by the caching allocator
  }
  EXPECT_FALSE(caching_allocator_enabled());
  EXPECT_EQ(c10::GetCPUAllocator(), c10::GetDefaultCPUAllocator());
  EXPECT_EQ(caching_allocator_stats().cached_bytes, 0u);
  EXPECT_EQ(live[12345].item<float>(), 12345.0f);
  live = at::Tensor();  // freed after the switch: goes back to the system, no crash
  EXPECT_EQ(caching_allocator_stats().cached_bytes, 0u);
}

TEST(CachingAllocator, ResultsAreUnchanged) {
  torch::manual_seed(3);
  auto a = torch::randn({700, 800}), b = torch::randn({800, 900});
  auto plain = torch::matmul(a, b);
  CachingOn on;
  for (int rep = 0; rep < 3; ++rep) {  // the second and third use recycled (dirty) blocks
    auto c = torch::matmul(a, b);
    EXPECT_TRUE(torch::equal(c, plain)) << "rep " << rep;
  }
}

TEST(CachingAllocator, RespectsTheCacheLimit) {
  CachingAllocatorOptions o;
  o.max_cached_bytes(8u << 20);
  set_caching_allocator(true, o);
  empty_cache();
  { auto t = torch::empty({16 << 20}, torch::kByte); }
  EXPECT_EQ(caching_allocator_stats().cached_bytes, 0u);  // over the limit: freed, not cached
  { auto t = torch::empty({6 << 20}, torch::kByte); }
  EXPECT_EQ(caching_allocator_stats().cached_bytes, 6u << 20);
  set_caching_allocator(false);
}

// The default decision (enable_caching_allocator_by_default, at the first model): each case runs in
// a fresh child process (a threadsafe death test re-runs the binary), since the decision is made
// once per process and the cases above have made it already.
namespace {
/// A user's own CPU allocator: libtorch's default, counting what it serves.
struct CountingAllocator final : c10::Allocator {
  mutable std::atomic<int64_t> served{0};
  c10::DataPtr allocate(std::size_t n) const override {
    ++served;
    return c10::GetDefaultCPUAllocator()->allocate(n);
  }
  c10::DeleterFnPtr raw_deleter() const override { return c10::GetDefaultCPUAllocator()->raw_deleter(); }
};

/// The first smplcap call: a body model (the synthetic one), whose constructor makes the default
/// decision (with `model` false, the decision itself, which is what the constructors call: cheaper),
/// then a large tensor; exits 0 when `check` holds, else 1, with the decision on stderr.
template <class Check>
void first_call_then(bool model, Check check) {
  if (model)
    body::SMPL m(body::make_synthetic_model());
  else
    enable_caching_allocator_by_default();
  at::Tensor big = torch::ones({1 << 22});  // 16 MiB: a block the caching allocator would take
  const bool ok = check();
  std::fprintf(stderr, "decision: %s\n", allocator_decision().c_str());
  std::exit(ok ? 0 : 1);
}
}  // namespace

TEST(CachingAllocatorDefault, IsOnAfterTheFirstCall) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        unsetenv("SMPLCAP_CACHING_ALLOCATOR");
        if (caching_allocator_enabled() || allocator_decision().rfind("pending", 0) != 0) std::exit(2);
        first_call_then(false, [] {
          return caching_allocator_enabled() && allocator_decision().rfind("caching: the default", 0) == 0;
        });
      },
      ::testing::ExitedWithCode(0), "decision: caching");
}

TEST(CachingAllocatorDefault, NeverReplacesTheProcesssOwnAllocator) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        unsetenv("SMPLCAP_CACHING_ALLOCATOR");
        static CountingAllocator mine;
        c10::SetCPUAllocator(&mine);  // the user's choice, made before any smplcap call
        first_call_then(true, [] {
          return c10::GetCPUAllocator() == &mine && !caching_allocator_enabled() && mine.served > 0;
        });
      },
      ::testing::ExitedWithCode(0), "decision: the process's own");
}

TEST(CachingAllocatorDefault, TheOptOutFunctionAndTheEnvironmentKeepLibtorchs) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        unsetenv("SMPLCAP_CACHING_ALLOCATOR");
        set_caching_allocator(false);  // the opt-out, before the first model
        first_call_then(false, [] {
          return c10::GetCPUAllocator() == c10::GetDefaultCPUAllocator() && !caching_allocator_enabled();
        });
      },
      ::testing::ExitedWithCode(0), "decision: libtorch's: set_caching_allocator\\(false\\)");
  EXPECT_EXIT(
      {
        setenv("SMPLCAP_CACHING_ALLOCATOR", "0", 1);
        first_call_then(false, [] {
          return c10::GetCPUAllocator() == c10::GetDefaultCPUAllocator() && !caching_allocator_enabled();
        });
      },
      ::testing::ExitedWithCode(0), "decision: libtorch's: SMPLCAP_CACHING_ALLOCATOR is off");
}
