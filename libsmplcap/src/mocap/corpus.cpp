// SPDX-License-Identifier: BSD-3-Clause
// The corpus runner (mocap/corpus.h).
#include "smplcap/mocap/corpus.h"

#include <chrono>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"

namespace smplcap::mocap {

namespace fs = std::filesystem;

namespace {

/// A whole non-negative integer, or -1.
int64_t parse_count(const std::string& s) {
  if (s.empty() || s.size() > 18) return -1;
  for (char c : s)
    if (c < '0' || c > '9') return -1;
  return std::stoll(s);
}

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

Shard checked(int64_t i, int64_t n, const std::string& source, const std::string& what) {
  SMPLCAP_CHECK(i >= 0 && n >= 1 && i < n, ConfigError, what,
                " is not a shard: expected I/N with 0 <= I < N (whole numbers), e.g. 0/4");
  return Shard{i, n, source};
}

}  // namespace

Shard resolve_shard(const std::string& spec) {
  if (!spec.empty()) {
    const size_t slash = spec.find('/');
    const int64_t i = slash == std::string::npos ? -1 : parse_count(spec.substr(0, slash));
    const int64_t n = slash == std::string::npos ? -1 : parse_count(spec.substr(slash + 1));
    return checked(i, n, "--shard", smplcap::str("--shard '", spec, "'"));
  }
  const std::string slurm_id = env("SLURM_ARRAY_TASK_ID");
  if (!slurm_id.empty()) {
    const std::string count = env("SLURM_ARRAY_TASK_COUNT"), min = env("SLURM_ARRAY_TASK_MIN");
    const int64_t first = min.empty() ? 0 : parse_count(min);
    SMPLCAP_CHECK(!count.empty(), ConfigError,
                  "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not: give the shard as --shard I/N");
    SMPLCAP_CHECK(first >= 0, ConfigError, "SLURM_ARRAY_TASK_MIN='", min, "' is not a whole number");
    const int64_t id = parse_count(slurm_id);
    return checked(id < 0 ? -1 : id - first, parse_count(count), "SLURM_ARRAY_TASK_ID",
                   smplcap::str("SLURM_ARRAY_TASK_ID='", slurm_id, "' (minus SLURM_ARRAY_TASK_MIN ", first,
                                ") of SLURM_ARRAY_TASK_COUNT='", count, "'"));
  }
  const std::string rank = env("RANK");
  if (!rank.empty()) {
    const std::string world = env("WORLD_SIZE");
    SMPLCAP_CHECK(!world.empty(), ConfigError, "RANK is set but WORLD_SIZE is not: give the shard as --shard I/N");
    return checked(parse_count(rank), parse_count(world), "RANK",
                   smplcap::str("RANK='", rank, "' of WORLD_SIZE='", world, "'"));
  }
  return Shard{};
}

std::vector<std::string> read_manifest(const std::string& path) {
  std::ifstream in(path);
  SMPLCAP_CHECK(in.good(), IoError, path, ": cannot read the manifest");
  const fs::path base = fs::path(path).parent_path();
  std::vector<std::string> videos;
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    size_t a = 0;
    while (a < line.size() && (line[a] == ' ' || line[a] == '\t')) ++a;
    line = line.substr(a);
    if (line.empty() || line[0] == '#') continue;
    const fs::path p(line);
    videos.push_back(p.is_absolute() || base.empty() ? p.string() : (base / p).string());
  }
  SMPLCAP_CHECK(!videos.empty(), ConfigError, path, ": the manifest names no video (one path per line; '#' starts a comment)");
  return videos;
}

std::vector<std::string> corpus_folder_names(const std::vector<std::string>& videos) {
  std::vector<std::string> names;
  std::map<std::string, int> seen;
  for (const auto& v : videos) {
    fs::path p(v);
    while (!p.empty() && p.filename().empty()) p = p.parent_path();  // "frames/" → "frames"
    std::string stem = p.stem().string();
    if (stem.empty()) stem = "video";
    const int k = ++seen[stem];
    names.push_back(k == 1 ? stem : smplcap::str(stem, "_", k));
  }
  // A later stem may equal an earlier name with a suffix ("a_2" and the second "a"): suffix again.
  std::map<std::string, int> used;
  for (auto& n : names)
    while (used[n]++ > 0) n += "_";
  return names;
}

int64_t CorpusSummary::count(const std::string& status) const {
  int64_t n = 0;
  for (const auto& e : entries) n += e.status == status ? 1 : 0;
  return n;
}

std::string CorpusSummary::to_text() const {
  std::ostringstream s;
  s << "video\tfolder\tstatus\tframes\tseconds\terror\n";
  double total = 0;
  int64_t frames = 0;
  for (const auto& e : entries) {
    std::string err = e.error;
    for (char& c : err)
      if (c == '\n' || c == '\t') c = ' ';
    s << e.video << "\t" << e.folder << "\t" << e.status << "\t" << e.frames << "\t" << e.seconds << "\t" << err << "\n";
    total += e.seconds, frames += e.frames;
  }
  s << "# shard " << shard.index << "/" << shard.count << " (" << shard.source << "): " << entries.size() << " of "
    << manifest_videos << " videos, " << count("done") << " done, " << count("skipped") << " skipped (complete), "
    << count("failed") << " failed; " << frames << " frames in " << total << " s\n";
  return s.str();
}

CorpusSummary capture_manifest(const std::string& manifest, const std::string& out_dir, nets::Hmr hmr,
                               const body::SMPL& body, const CorpusOptions& o) {
  CorpusSummary summary;
  summary.shard = resolve_shard(o.shard());
  const auto videos = read_manifest(manifest);
  const auto names = corpus_folder_names(videos);
  summary.manifest_videos = int64_t(videos.size());
  fs::create_directories(out_dir);
  const Shard& sh = summary.shard;
  for (size_t i = 0; i < videos.size(); ++i) {
    if (int64_t(i) % sh.count != sh.index) continue;
    CorpusEntry e;
    e.video = videos[i];
    e.folder = (fs::path(out_dir) / names[i]).string();
    const auto started = std::chrono::steady_clock::now();
    if (fs::exists(fs::path(e.folder) / "result.h5")) {
      e.status = "skipped";
      log_info("corpus: ", e.video, ": ", e.folder, " is complete (result.h5); skipped");
    } else {
      log_info("corpus [", i + 1, "/", videos.size(), "]: ", e.video, " -> ", e.folder);
      // A killed run's temporary files (write_atomically's <name>.tmp.<pid>.<n>) go; the rest is rewritten.
      std::error_code ec;
      if (fs::is_directory(e.folder, ec))
        for (const auto& f : fs::directory_iterator(e.folder, ec))
          if (f.path().filename().string().find(".tmp.") != std::string::npos) fs::remove(f.path(), ec);
      try {
        auto result = video::capture(e.video, "", hmr, body, o.capture());
        write_capture_folder(result, e.video, e.folder, o.folder());
        e.status = "done";
        e.frames = result.num_frames();
      } catch (const std::exception& ex) {
        e.status = "failed";
        e.error = ex.what();
        log_warning("corpus: ", e.video, " failed and is skipped: ", e.error);
      }
    }
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    summary.entries.push_back(std::move(e));
  }
  summary.summary_file = (fs::path(out_dir) / smplcap::str("summary_", sh.index, "of", sh.count, ".tsv")).string();
  write_file_atomically(summary.summary_file, summary.to_text());
  return summary;
}

}  // namespace smplcap::mocap
