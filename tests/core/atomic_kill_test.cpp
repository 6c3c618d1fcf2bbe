// SPDX-License-Identifier: BSD-3-Clause
// write_atomically under SIGKILL (issue 33): a forked child writes a file over an old one and is
// killed mid-write (half the new bytes written and flushed, the writer paused) and again just after
// write_atomically returned. The old file, held by a hard link, keeps its bytes and its inode until
// the rename; the target never holds partial bytes; what a killed writer leaves is only under a
// temporary name ("<target>.tmp.<child pid>.<n>"), never the target's.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "smplcap/core/fs.h"
#include "test_util.h"

namespace {

std::string atomic_kill_read(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

ino_t atomic_kill_inode(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? st.st_ino : 0;
}

/// Forks a child that writes `fresh` to `target` with write_atomically: half the bytes, a byte on
/// `ready` (the parent's cue), a pause until killed (mid == true); or the whole file and, after
/// write_atomically returned, the cue and a pause (mid == false). Returns the child's pid.
pid_t atomic_kill_spawn(const std::string& target, const std::string& fresh, bool mid, int ready) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  smplcap::write_atomically(target, [&](const std::string& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) _exit(3);
    const size_t half = fresh.size() / 2;
    std::fwrite(fresh.data(), 1, mid ? half : fresh.size(), f);
    std::fflush(f);
    if (mid) {
      char c = 'm';
      if (::write(ready, &c, 1) != 1) _exit(4);
      for (;;) ::pause();
    }
    std::fclose(f);
  });
  char c = 'd';
  if (::write(ready, &c, 1) != 1) _exit(4);
  for (;;) ::pause();
}

}  // namespace

TEST(AtomicWrite, KilledMidWriteLeavesTheOldFile) {
  namespace fs = std::filesystem;
  const auto dir = smplcap::testing::temp_dir("atomic_kill");
  const std::string target = dir + "/out.bin", link = dir + "/../atomic_kill_old_link";
  const std::string old_bytes(3000, 'o');
  std::string fresh(100000, 'n');
  for (size_t i = 0; i < fresh.size(); i += 7) fresh[i] = char('a' + i % 26);
  for (bool mid : {true, false}) {
    SCOPED_TRACE(mid ? "killed mid-write" : "killed after write_atomically returned");
    fs::remove_all(dir);
    fs::create_directories(dir);
    smplcap::write_file_atomically(target, old_bytes);
    fs::remove(link);
    fs::create_hard_link(target, link);  // the old file, whatever happens to its name
    const ino_t old_inode = atomic_kill_inode(target);
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = atomic_kill_spawn(target, fresh, mid, fds[1]);
    ASSERT_GT(pid, 0);
    char cue = 0;
    ASSERT_EQ(::read(fds[0], &cue, 1), 1) << "the child wrote nothing";
    ::close(fds[0]);
    ::close(fds[1]);
    // The cue came: the child is paused at the chosen point. Before the kill, the target is the old
    // file (mid-write) or the complete new one (after the return), never partial bytes.
    if (mid) {
      EXPECT_EQ(atomic_kill_inode(target), old_inode) << "the target was replaced before the write finished";
      EXPECT_EQ(atomic_kill_read(target), old_bytes) << "the target holds partial bytes mid-write";
      const std::string tmp_prefix = "out.bin.tmp." + std::to_string(pid) + ".";
      bool saw_temp = false;
      for (const auto& e : fs::directory_iterator(dir)) {
        const auto n = e.path().filename().string();
        if (n.rfind(tmp_prefix, 0) == 0) {
          saw_temp = true;
          EXPECT_EQ(fs::file_size(e.path()), fresh.size() / 2) << n;
        }
      }
      EXPECT_TRUE(saw_temp) << "no temporary file " << tmp_prefix << "* while writing";
    }
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;
    EXPECT_EQ(atomic_kill_read(link), old_bytes) << "the old file's bytes changed";
    if (mid) {
      EXPECT_EQ(atomic_kill_read(target), old_bytes);
      EXPECT_EQ(atomic_kill_inode(target), old_inode);
    } else {
      EXPECT_EQ(atomic_kill_read(target), fresh);
      EXPECT_NE(atomic_kill_inode(target), old_inode) << "written in place, not renamed";
    }
    // What is left: the target, and (mid-write) the killed child's temporary file only.
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto n = e.path().filename().string();
      if (n == "out.bin") continue;
      EXPECT_TRUE(mid && n.rfind("out.bin.tmp." + std::to_string(pid) + ".", 0) == 0) << "left behind: " << n;
    }
  }
  fs::remove(link);
}
