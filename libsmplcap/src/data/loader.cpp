// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/data/loader.h"

#include <torch/types.h>

#include <atomic>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "preprocess_impl.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/body/joint_sets.h"

namespace smplcap::data {

struct MixedLoader::Impl {
  std::vector<Annotations> datasets;
  std::vector<double> weights;
  at::Tensor mocap_pose, mocap_betas;
  LoaderOptions options;

  // Images that failed to load (skip_bad): each is warned about once, not every time it is drawn.
  mutable std::mutex warned_mu;
  mutable std::set<std::string> warned;

  // Prefetch state.
  std::mutex mu;
  std::condition_variable cv_work, cv_done;
  std::map<int64_t, std::pair<Batch, std::exception_ptr>> ready;
  int64_t next_consume = 0, next_produce = 0;
  bool stop = false;
  std::vector<std::thread> workers;

  void start(int64_t first) {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = false;
      ready.clear();
      next_consume = next_produce = first;
    }
    for (int w = 0; w < options.num_workers(); ++w) workers.emplace_back([this] { work(); });
  }
  void halt() {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
    }
    cv_work.notify_all();
    for (auto& t : workers) t.join();
    workers.clear();
  }
  void work() {
    for (;;) {
      int64_t b;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv_work.wait(lock, [&] { return stop || next_produce < next_consume + options.prefetch(); });
        if (stop) return;
        b = next_produce++;
      }
      Batch batch;
      std::exception_ptr err;
      try {
        batch = make(b);
      } catch (...) {
        err = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        ready[b] = {std::move(batch), err};
      }
      cv_done.notify_all();
    }
  }

  Batch make(int64_t b) const {
    const LoaderOptions& o = options;
    const int B = o.batch_size(), S = static_cast<int>(o.sample().crop().crop_size());
    // One generator per batch, seeded from (seed, b): the result does not depend on which worker
    // runs it or in what order batches finish.
    std::seed_seq seq{static_cast<uint32_t>(o.seed()), static_cast<uint32_t>(o.seed() >> 32), static_cast<uint32_t>(b),
                      static_cast<uint32_t>(static_cast<uint64_t>(b) >> 32), 0x5eedu};
    std::mt19937_64 rng(seq);
    std::discrete_distribution<int> pick(weights.begin(), weights.end());
    Batch out;
    out.index = b;
    out.images = torch::empty({B, 3, S, S});
    out.keypoints2d = torch::empty({B, body::kNumKeypoints, 3});
    out.keypoints3d = torch::empty({B, body::kNumKeypoints, 4});
    out.pose = torch::empty({B, 72});
    out.betas = torch::empty({B, 10});
    out.height = torch::empty({B});
    out.has_2d = torch::empty({B}, torch::kBool);
    out.has_3d = torch::empty({B}, torch::kBool);
    out.has_smpl = torch::empty({B}, torch::kBool);
    out.has_height = torch::empty({B}, torch::kBool);
    out.dataset = torch::empty({B}, torch::kLong);
    out.sample = torch::empty({B}, torch::kLong);
    out.transforms = torch::empty({B, 2, 3}, torch::kDouble);
    for (int j = 0; j < B; ++j) {
      for (int attempt = 0;; ++attempt) {
        const int d = pick(rng);
        const Annotations& ds = datasets[static_cast<size_t>(d)];
        const int64_t i = std::uniform_int_distribution<int64_t>(0, ds.size() - 1)(rng);
        const AugmentParams aug = sample_augment(o.sample(), rng);
        Annotation ann = ds.at(i);
        cv::Mat rgb;
        try {
          rgb = detail::imread_rgb(ann.image_path, str(ds.source, ": sample ", i));
        } catch (const IoError& e) {
          if (!o.skip_bad() || attempt >= 100) throw;
          bool first = false;
          {
            std::lock_guard<std::mutex> lock(warned_mu);
            first = warned.insert(ann.image_path).second;
          }
          if (first) log_warning(e.what(), " (skipped whenever it is drawn; warned once)");
          continue;
        }
        const CropTransform t = crop_transform(ann, o.sample().crop(), aug);
        detail::warp_to_chw(rgb, t, o.sample().crop(), out.images[j].data_ptr<float>());
        detail::transform_labels(ann, t, out.keypoints2d[j].data_ptr<float>(), out.keypoints3d[j].data_ptr<float>(),
                                 out.pose[j].data_ptr<float>());
        out.betas[j].copy_(ann.betas);
        out.height[j] = ann.height;
        out.has_2d[j] = ann.has_2d;
        out.has_3d[j] = ann.has_3d;
        out.has_smpl[j] = ann.has_smpl;
        out.has_height[j] = ann.has_height;
        out.dataset[j] = d;
        out.sample[j] = i;
        for (int k = 0; k < 6; ++k) out.transforms[j][k / 3][k % 3] = t.A[static_cast<size_t>(k)];
        break;
      }
    }
    const int64_t M = static_cast<int64_t>(o.mocap_factor()) * B;
    if (mocap_pose.defined() && M > 0) {
      std::uniform_int_distribution<int64_t> u(0, mocap_pose.size(0) - 1);
      std::vector<int64_t> idx(static_cast<size_t>(M));
      for (auto& v : idx) v = u(rng);
      at::Tensor ti = torch::tensor(idx, torch::kLong);
      out.mocap_pose = mocap_pose.index_select(0, ti);
      out.mocap_betas = mocap_betas.index_select(0, ti);
    } else {
      out.mocap_pose = torch::zeros({0, 72});
      out.mocap_betas = torch::zeros({0, 10});
    }
    return out;
  }
};

MixedLoader::MixedLoader(std::vector<Annotations> datasets, std::vector<double> weights, std::vector<MocapSet> mocap,
                         LoaderOptions options)
    : impl_(std::make_unique<Impl>()) {
  SMPLCAP_CHECK(!datasets.empty(), ConfigError, "MixedLoader: no datasets");
  SMPLCAP_CHECK(options.batch_size() > 0 && options.prefetch() > 0 && options.num_workers() >= 0, ConfigError,
                "MixedLoader: batch_size and prefetch must be > 0, num_workers >= 0");
  if (weights.empty())
    for (const auto& d : datasets) weights.push_back(static_cast<double>(d.size()));
  SMPLCAP_CHECK(weights.size() == datasets.size(), ConfigError, "MixedLoader: ", weights.size(), " weights for ",
                datasets.size(), " datasets");
  double total = 0;
  for (size_t k = 0; k < weights.size(); ++k) {
    SMPLCAP_CHECK(weights[k] >= 0, ConfigError, "MixedLoader: negative weight for ", datasets[k].source);
    if (datasets[k].size() == 0) weights[k] = 0;
    total += weights[k];
  }
  SMPLCAP_CHECK(total > 0, ConfigError, "MixedLoader: every dataset is empty or has weight 0");
  for (auto& w : weights) w /= total;
  std::vector<at::Tensor> poses, betas;
  for (const auto& m : mocap)
    if (m.size() > 0) {
      poses.push_back(m.pose.to(torch::kFloat));
      betas.push_back(m.betas.to(torch::kFloat));
    }
  if (!poses.empty()) {
    impl_->mocap_pose = torch::cat(poses).contiguous();
    impl_->mocap_betas = torch::cat(betas).contiguous();
  }
  impl_->datasets = std::move(datasets);
  impl_->weights = std::move(weights);
  impl_->options = options;
  impl_->start(0);
}

MixedLoader::~MixedLoader() { impl_->halt(); }

Batch MixedLoader::batch(int64_t b) const { return impl_->make(b); }

Batch MixedLoader::next() {
  Impl& s = *impl_;
  if (s.options.num_workers() == 0) return s.make(s.next_consume++);
  std::unique_lock<std::mutex> lock(s.mu);
  const int64_t b = s.next_consume;
  s.cv_done.wait(lock, [&] { return s.ready.count(b) > 0; });
  auto item = std::move(s.ready[b]);
  s.ready.erase(b);
  ++s.next_consume;
  lock.unlock();
  s.cv_work.notify_all();
  if (item.second) std::rethrow_exception(item.second);
  return std::move(item.first);
}

void MixedLoader::reset(int64_t start) {
  impl_->halt();
  impl_->start(start);
}

const std::vector<Annotations>& MixedLoader::datasets() const { return impl_->datasets; }
const LoaderOptions& MixedLoader::options() const { return impl_->options; }
const std::vector<double>& MixedLoader::weights() const { return impl_->weights; }

}  // namespace smplcap::data
