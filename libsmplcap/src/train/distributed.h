// SPDX-License-Identifier: BSD-3-Clause
// Data-parallel communication for the trainer (private): libtorch's c10d with the Gloo backend,
// rendezvous through a FileStore (one machine: nothing listens on the network) or a TCPStore at
// master_addr:master_port, as torchrun does (several machines).
#pragma once

#include <ATen/core/Tensor.h>

#include <memory>
#include <string>
#include <vector>

namespace smplcap::train::detail {

class Distributed {
 public:
  /// Joins the group (blocks until all `world_size` ranks have joined, up to `timeout_s`).
  /// `store_file` not empty: the rendezvous is a c10d::FileStore at that path, shared by the ranks
  /// of one machine (what `smplcap train --nproc` uses: no store socket at all). Empty: a TCPStore
  /// that rank 0 serves on master_addr:port -- libtorch binds it to every interface, and it
  /// trusts whoever connects (docs/training.md). Gloo's own pairs bind to master_addr's address
  /// (the loopback device for 127.0.0.1). ConfigError when this build has no Gloo support or the
  /// rendezvous fails.
  Distributed(const std::string& master_addr, int port, int rank, int world_size, double timeout_s = 300,
              const std::string& store_file = "");
  ~Distributed();
  /// Averages tensors in place over the ranks (flattened into one buffer, one all-reduce).
  void all_reduce_mean(const std::vector<at::Tensor>& tensors);
  /// Copies rank `root`'s values into every rank's tensors, in place.
  void broadcast(const std::vector<at::Tensor>& tensors, int root = 0);
  void barrier();
  int rank() const { return rank_; }
  int world_size() const { return world_; }
  /// Whether this build can train on several processes.
  static bool available();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rank_ = 0, world_ = 1;
};

}  // namespace smplcap::train::detail
