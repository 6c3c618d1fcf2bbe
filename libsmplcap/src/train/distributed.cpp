// SPDX-License-Identifier: BSD-3-Clause
#include "train/distributed.h"

#include <torch/torch.h>

#include <chrono>

#include "smplcap/core/error.h"

#ifdef SMPLCAP_HAS_GLOO
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#endif

namespace smplcap::train::detail {

#ifdef SMPLCAP_HAS_GLOO
struct Distributed::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;
};

bool Distributed::available() { return true; }

Distributed::Distributed(const std::string& addr, int port, int rank, int world, double timeout_s,
                         const std::string& store_file)
    : impl_(std::make_unique<Impl>()), rank_(rank), world_(world) {
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  try {
    if (!store_file.empty()) {
      impl_->store = c10::make_intrusive<c10d::FileStore>(store_file, world);
      impl_->store->setTimeout(timeout);
    } else {
      c10d::TCPStoreOptions so;
      so.port = static_cast<std::uint16_t>(port);
      so.isServer = rank == 0;
      so.numWorkers = static_cast<std::size_t>(world);
      so.waitWorkers = true;
      so.timeout = timeout;
      impl_->store = c10::make_intrusive<c10d::TCPStore>(addr, so);
    }
    auto opts = c10d::ProcessGroupGloo::Options::create(timeout);
    opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(addr));
    impl_->pg = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, rank, world, opts);
  } catch (const std::exception& e) {
    throw ConfigError(str("distributed: rank ", rank, " of ", world, " could not join the group at ", addr, ":", port,
                          " (dist.master_addr / dist.master_port, MASTER_ADDR / MASTER_PORT): ", e.what()));
  }
}

Distributed::~Distributed() = default;

void Distributed::all_reduce_mean(const std::vector<at::Tensor>& tensors) {
  if (tensors.empty()) return;
  std::vector<at::Tensor> flat_parts;
  for (const auto& t : tensors) flat_parts.push_back(t.reshape({-1}));
  std::vector<at::Tensor> buf{torch::cat(flat_parts)};
  impl_->pg->allreduce(buf)->wait();
  buf[0].div_(world_);
  int64_t off = 0;
  for (const auto& t : tensors) {
    t.copy_(buf[0].narrow(0, off, t.numel()).view_as(t));
    off += t.numel();
  }
}

void Distributed::broadcast(const std::vector<at::Tensor>& tensors, int root) {
  if (tensors.empty()) return;
  std::vector<at::Tensor> flat_parts;
  for (const auto& t : tensors) flat_parts.push_back(t.reshape({-1}).to(torch::kFloat));
  std::vector<at::Tensor> buf{torch::cat(flat_parts)};
  c10d::BroadcastOptions o;
  o.rootRank = root;
  impl_->pg->broadcast(buf, o)->wait();
  int64_t off = 0;
  for (const auto& t : tensors) {
    t.copy_(buf[0].narrow(0, off, t.numel()).view_as(t));
    off += t.numel();
  }
}

void Distributed::barrier() { impl_->pg->barrier()->wait(); }

#else
struct Distributed::Impl {};
bool Distributed::available() { return false; }
Distributed::Distributed(const std::string&, int, int rank, int world, double, const std::string&)
    : rank_(rank), world_(world) {
  throw ConfigError(str("config key 'dist.world_size': ", world,
                        ": this build has no distributed support (build with libgloo-dev installed)"));
}
Distributed::~Distributed() = default;
void Distributed::all_reduce_mean(const std::vector<at::Tensor>&) {}
void Distributed::broadcast(const std::vector<at::Tensor>&, int) {}
void Distributed::barrier() {}
#endif

}  // namespace smplcap::train::detail
