// SPDX-License-Identifier: BSD-3-Clause
// One case per finding of the io fuzz targets (docs/fuzzing.md): the committed reproducer of
// fuzz/regressions/<target>/ must give a clean smplcap::FormatError that names the file and says
// what was expected, instead of the crash, leak, undefined behaviour or unbounded allocation it
// caused. tools/fuzz.sh replays the same files through the fuzz targets.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "smplcap/core/error.h"
#include "smplcap/io/array_dict.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/mat.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/pickle.h"
#include "test_util.h"

namespace smplcap {
namespace {

/// fuzz/regressions/<rel> of this checkout (next to tests/samples). A missing file fails the test.
std::string reproducer(const std::string& rel) {
  const std::string p =
      (std::filesystem::path(SMPLCAP_SAMPLES) / ".." / ".." / "fuzz" / "regressions" / rel).lexically_normal().string();
  EXPECT_TRUE(std::filesystem::is_regular_file(p)) << p;
  return p;
}

/// The message of the FormatError that f throws; a failure when it throws nothing (any other
/// exception escapes and fails the test too).
std::string format_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const FormatError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a smplcap::FormatError";
  return "";
}

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << "message: " << (msg)

/// A copy of the MAT reproducer `p` under the test's scratch folder, padded with zero bytes to the
/// size its one variable's tag declares. The reproducers were cut short by the fuzzer, which
/// read_mat_variable now refuses first ("truncated MAT file"); padded, they still reach the checks
/// they were found for.
std::string padded_mat(const std::string& p) {
  std::string bytes;
  {
    std::ifstream in(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  EXPECT_GE(bytes.size(), 136u) << p;
  if (bytes.size() < 136) return p;
  uint32_t declared = 0;
  std::memcpy(&declared, bytes.data() + 132, 4);  // little-endian file, little-endian host
  const std::string out = smplcap::testing::temp_dir("fuzz_mat_padded") + "/" + std::filesystem::path(p).filename().string();
  if (bytes.size() < 136 + size_t(declared)) bytes.resize(136 + size_t(declared), '\0');
  std::ofstream(out, std::ios::binary) << bytes;
  return out;
}

// ---- BVH -------------------------------------------------------------------------------------------

TEST(FuzzRegressions, BvhInfiniteFrameCount) {
  // Was: static_cast<int64_t>(inf) (undefined behaviour), then an allocation of that many frames.
  for (const char* f : {"bvh/frames_inf.bvh", "bvh/frames_1e300.bvh"}) {
    const std::string p = reproducer(f);
    const std::string m = format_error([&] { io::read_bvh(p); });
    EXPECT_HAS(m, p + ":8: expected a frame count after 'Frames:', got '");
  }
}

TEST(FuzzRegressions, BvhFrameCountBeyondTheData) {
  // Was: torch::empty({1e11, 3}) (2.4 TB) from a 134-byte file, before reading a value.
  const std::string p = reproducer("bvh/frames_more_than_data.bvh");
  const std::string m = format_error([&] { io::read_bvh(p); });
  EXPECT_HAS(m, p + ":");
  EXPECT_HAS(m, "'Frames: 100000000000' but the file ends after 1 frame lines");
  // A skeleton without channels: one (empty) line per frame at least.
  EXPECT_HAS(format_error([] {
               io::parse_bvh("HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 0 } MOTION Frames: 1000000000000 Frame Time: 1\n", "c0.bvh");
             }),
             "c0.bvh:1: 'Frames: 1000000000000' but only 1 bytes follow");
  // Within the data: read as before.
  const std::string ok = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\n"
                         "Frames: 2\nFrame Time: 0.5\n1 2 3\n4 5 6\n";
  EXPECT_EQ(io::parse_bvh(ok, "mem").num_frames, 2);
  std::string three = ok;
  three.replace(three.find("Frames: 2"), 9, "Frames: 3");
  EXPECT_HAS(format_error([&] { io::parse_bvh(three, "mem"); }), "'Frames: 3' but the file ends after 2 frame lines");
}

TEST(FuzzRegressions, BvhDeepNestingIsRefusedNotAStackOverflow) {
  const std::string p = reproducer("bvh/nested_1100_joints.bvh");
  const std::string m = format_error([&] { io::read_bvh(p); });
  EXPECT_HAS(m, p);
  EXPECT_HAS(m, "joints nested more than 1000 levels deep");
  // 200000 levels overflowed the stack of the recursive parser (ASan: stack-overflow).
  std::string deep = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n";
  for (int i = 0; i < 200000; ++i) deep += "JOINT j\n{\nOFFSET 0 0 0\n";
  EXPECT_HAS(format_error([&] { io::parse_bvh(deep, "deep.bvh"); }), "deep.bvh:");
  // 999 levels (a 1000-joint chain) still read.
  std::string chain = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n";
  for (int i = 0; i < 999; ++i) chain += "JOINT j\n{\nOFFSET 0 0 0\n";
  chain += std::string(1000, '}') + "\nMOTION\nFrames: 0\nFrame Time: 1\n";
  EXPECT_EQ(io::parse_bvh(chain, "chain.bvh").joints.size(), 1000u);
}

// ---- Pickle ----------------------------------------------------------------------------------------

TEST(FuzzRegressions, PickleContainerHoldingItself) {
  // Was: a shared_ptr cycle (l = []; l.append(l) through the memo), leaked (LeakSanitizer).
  for (const char* f : {"pickle/list_holds_itself.pkl", "pickle/dict_holds_itself.pkl"}) {
    const std::string p = reproducer(f);
    const std::string m = format_error([&] { io::unpickle_file(p); });
    EXPECT_HAS(m, p + ": recursive structure (a container that holds itself)");
  }
  const std::string dict = reproducer("pickle/dict_holds_itself.pkl");
  const std::string pkl = (std::filesystem::temp_directory_path() / "smplcap_fuzz_regression_dict.pkl").string();
  std::filesystem::copy_file(dict, pkl, std::filesystem::copy_options::overwrite_existing);
  EXPECT_HAS(format_error([&] { io::read_array_dict(pkl); }), "recursive structure");
  std::filesystem::remove(pkl);
  // DUP makes one without the memo: EMPTY_LIST DUP APPEND STOP.
  EXPECT_HAS(format_error([] { io::unpickle(std::string("\x80\x02]2a.", 6), "dup.pkl"); }), "dup.pkl: recursive");
  // Shared (not cyclic) values are fine: [x, x] through the memo.
  auto v = io::unpickle(std::string("\x80\x02](]q\x00" "h\x00" "e.", 11), "shared.pkl");
  ASSERT_EQ(v->items.size(), 2u);
  EXPECT_EQ(v->items[0], v->items[1]);
}

// ---- MAT ---------------------------------------------------------------------------------------------

TEST(FuzzRegressions, MatCharacterDataOfUnknownType) {
  // Was: heap-buffer-overflow in MatValue::string() (0-byte elements read as 2-byte ones).
  const std::string cut = reproducer("mat/char_field_of_unknown_type.mat");
  EXPECT_HAS(format_error([&] { io::read_mat_variable(cut, "annolist"); }), cut + ": truncated MAT file");
  const std::string p = padded_mat(cut);
  io::MatVariable var = io::read_mat_variable(p, "annolist");
  io::MatValue name = var.value().field("name");
  ASSERT_TRUE(name.is_char());
  const std::string m = format_error([&] { (void)name.string(); });
  EXPECT_HAS(m, p + ": 'annolist'.name");
  EXPECT_HAS(m, "character data of 0-byte elements (expected 1 or 2)");
  EXPECT_TRUE(std::isnan(name.scalar()));
}

TEST(FuzzRegressions, MatFieldDeclaringMoreThanTheFileHolds) {
  // Was: a timeout (matio allocating and clearing 13 GB for a 587-byte file).
  const std::string cut = reproducer("mat/struct_field_declares_1.6e9_doubles.mat");
  EXPECT_HAS(format_error([&] { io::read_mat_variable(cut, "annolist"); }), cut + ": truncated MAT file");
  const std::string p = padded_mat(cut);
  const std::string m = format_error([&] { io::read_mat_variable(p, "annolist"); });
  EXPECT_HAS(m, p + ": 'annolist': declares 1627389955 elements, more than the file's data can hold");
}

// ---- npz / HDF5 --------------------------------------------------------------------------------------

TEST(FuzzRegressions, NpzEntryDeclaringMoreThanItsBytes) {
  const std::string stored = reproducer("npz/stored_declares_2gib.npz");
  std::string m = format_error([&] { io::read_npz(stored); });
  EXPECT_HAS(m, stored);
  EXPECT_HAS(m, "'v.npy'");
  const std::string deflated = reproducer("npz/deflate_longer_than_declared.npz");
  m = format_error([&] { io::read_npz(deflated); });
  EXPECT_HAS(m, deflated);
  EXPECT_HAS(m, "'v.npy'");
}

TEST(FuzzRegressions, NpyEmptyArrayWithHugeDimensions) {
  // fuzz_npy (CI run of 2026-12-22): shape (0, 10^17, 10^17) holds no items, but its strides
  // overflow int64, and libtorch's reshape threw "Expected !is_symbolic()" (not a smplcap error).
  const std::string p = reproducer("npy/empty_with_huge_dims.npy");
  const std::string m = format_error([&] { io::read_npy(p); });
  EXPECT_HAS(m, p);
  EXPECT_HAS(m, "shape too large");
  // Empty arrays whose strides fit still read, with their shape.
  const at::Tensor t = io::parse_npy(io::format_npy(torch::zeros({0, 3, 1000}, at::kDouble)), "e.npy").tensor;
  EXPECT_EQ(t.sizes(), (std::vector<int64_t>{0, 3, 1000}));
}

TEST(FuzzRegressions, Hdf5DatasetLargerThanItsStorage) {
  // A 20000 × 20000 float64 dataset that was never written: 1.4 kB of file, 3.2 GB of fill values.
  const std::string p = reproducer("hdf5/unwritten_20000x20000_dataset.h5");
  const std::string m = format_error([&] { io::read_array_dict(p); });
  EXPECT_HAS(m, p + ": '/v_template': its shape needs 3200000000 bytes, but the file stores 0 bytes");
}

TEST(FuzzRegressions, Hdf5CorruptHeaderIsAnError) {
  // libhdf5 leaks inside itself on this one (fuzz/lsan.supp); smplcap must still just report it.
  const std::string p = reproducer("hdf5/libhdf5_leak_on_corrupt_header.h5");
  EXPECT_THROW(io::read_array_dict(p), Error);
}

}  // namespace
}  // namespace smplcap
