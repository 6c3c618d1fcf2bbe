// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The corpus runner (docs/video.md, "A corpus"): many videos captured into one capture folder each
/// (mocap/capture_folder.h), split between processes and machines.
///
///   - The manifest: one video per line (a file or a frame folder); blank lines and lines starting
///     with '#' are skipped; a relative path is relative to the manifest's folder.
///   - Video i of the manifest (its i-th video line, from 0) goes to `<out>/<name>/`, name = the
///     video's file stem ("_2", "_3", ... appended to repeated stems, counting in manifest order,
///     so every shard names every video alike), and belongs to shard i mod N.
///   - A folder holding result.h5 is complete (write_capture_folder writes it last, atomically) and
///     is skipped; a killed run leaves none, so its video is captured again on the next run (the
///     killed writer's temporary files, `*.tmp.*`, removed first).
///   - A video that fails (unreadable, no person, ...) is reported and the others go on.
///   - The summary: one line per video of the shard (status done / skipped / failed, frames,
///     seconds, the error), written to `<out>/summary_<I>of<N>.tsv` (atomically).
///
/// The shard (resolve_shard): "I/N" when given (`--shard`), else Slurm job arrays'
/// SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (the ID counted from SLURM_ARRAY_TASK_MIN, default 0),
/// else torchrun's RANK / WORLD_SIZE, else 0/1.
///
/// Example:
/// \code
///   auto s = smplcap::mocap::capture_manifest("videos.txt", "captures/", hmr, body,
///                                              smplcap::mocap::CorpusOptions().shard("0/4"));
///   std::cout << s.to_text();
/// \endcode
#pragma once

#include <torch/arg.h>

#include <cstdint>
#include <string>
#include <vector>

#include "smplcap/mocap/capture_folder.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/capture.h"

namespace smplcap::mocap {

/// One process's part of a corpus: index in [0, count).
struct Shard {
  int64_t index = 0, count = 1;
  /// Where it came from: "--shard", "SLURM_ARRAY_TASK_ID", "RANK" or "default".
  std::string source = "default";
};

/// The shard from `spec` ("I/N", 0 <= I < N) when not empty, else from the environment (the file
/// comment's order). ConfigError naming the text or variable when it is not a shard.
Shard resolve_shard(const std::string& spec = "");

/// The manifest's videos in order (the file comment's rules). IoError when it cannot be read,
/// ConfigError when it names no video.
std::vector<std::string> read_manifest(const std::string& path);

/// The result folder names of `videos` (the file comment's rule), one per video, in order.
std::vector<std::string> corpus_folder_names(const std::vector<std::string>& videos);

struct CorpusOptions {
  TORCH_ARG(video::CaptureOptions, capture) = {};
  TORCH_ARG(CaptureFolderOptions, folder) = {};
  /// "I/N", or "" = from the environment (resolve_shard).
  TORCH_ARG(std::string, shard) = "";
};

/// One video of the summary.
struct CorpusEntry {
  std::string video, folder;
  std::string status;  ///< "done", "skipped" (complete before), "failed"
  int64_t frames = 0;  ///< frames captured (done), 0 otherwise
  double seconds = 0;  ///< wall seconds spent on it
  std::string error;   ///< the failure's message ("" unless failed)
};

struct CorpusSummary {
  Shard shard;
  int64_t manifest_videos = 0;       ///< videos in the whole manifest
  std::vector<CorpusEntry> entries;  ///< this shard's videos, in manifest order
  std::string summary_file;          ///< <out>/summary_<I>of<N>.tsv
  int64_t count(const std::string& status) const;
  /// The table: a header line, then one tab-separated line per entry (video, folder, status,
  /// frames, seconds, error), then a line of totals.
  std::string to_text() const;
};

/// Captures this shard's videos of `manifest` into `out_dir` (created): each with video::capture
/// (the built-in detector; options.capture()) and write_capture_folder (options.folder()), complete
/// folders skipped, failures recorded and skipped; writes the summary file and returns it.
CorpusSummary capture_manifest(const std::string& manifest, const std::string& out_dir, nets::Hmr hmr,
                               const body::SMPL& body, const CorpusOptions& options = {});

}  // namespace smplcap::mocap
