// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cstdlib>
#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/array_dict.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/pickle.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::io;
using namespace std::string_literals;

namespace {

std::string expect_format_error(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const FormatError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no FormatError";
  return "";
}

/// Python-generated fixtures (real numpy/scipy, emulated chumpy); empty when Python is unusable.
std::string python_fixtures() {
  static std::string dir = [] {
    // One folder per test: ctest runs each test as its own process, two at a time, and a shared
    // folder was removed and rewritten by one while the other read it.
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string d = smplcap::testing::temp_dir(std::string("py_pickles_") + (info ? info->name() : "all"));
    // __FILE__ may be relative to the test build folder (the parent of SMPLCAP_TEST_TMP).
    std::filesystem::path src(__FILE__);
    if (src.is_relative()) src = std::filesystem::path(SMPLCAP_TEST_TMP).parent_path() / src;
    std::string script = (src.parent_path() / "make_pickles.py").string();
    std::string cmd = "/usr/bin/python3 '" + script + "' '" + d + "' > '" + d + "/log.txt' 2>&1";
    return std::system(cmd.c_str()) == 0 ? d : std::string();
  }();
  return dir;
}

std::string u32le(uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((v >> (8 * i)) & 0xFF);
  return s;
}

/// A Python 2 (cPickle protocol 2) style SMPL pickle: BINSTRING / SHORT_BINSTRING keys and raw bytes.
std::string python2_style_pickle(const at::Tensor& v, const at::Tensor& jreg_data) {
  auto ndarray = [](const at::Tensor& t, const std::string& dt) {
    std::string raw(static_cast<const char*>(t.data_ptr()), t.numel() * t.element_size());
    std::string s = "cnumpy.core.multiarray\n_reconstruct\nq\x01" "cnumpy\nndarray\nq\x02K\x00\x85U\x01"s "b\x87R(K\x01";
    s += "(";
    for (int64_t d : t.sizes()) s += "J" + u32le(static_cast<uint32_t>(d));
    s += "t";
    s += "cnumpy\ndtype\nU\x02"s + dt + "K\x00K\x01\x87R(K\x03U\x01<NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00tb"s;
    s += "\x89T" + u32le(static_cast<uint32_t>(raw.size())) + raw + "tb";
    return s;
  };
  std::string s = "\x80\x02}q\x00("s;
  s += "U\x0av_template";
  s += "cchumpy.ch\nCh\nq\x05)\x81}(U\x01x" + ndarray(v, "f8") +
       "U\x0b_dirty_varsc__builtin__\nset\n]\x85RU\x04_itrNU\x0b_make_dense\x89U\x0c_make_sparse\x89"
       "U\x10_depends_on_deps}ub";
  s += "U\x04" "data" + ndarray(jreg_data, "f8");
  s += "U\x08" "bs_styleU\x03lbs";
  s += "u.";
  return s;
}

}  // namespace

TEST(Pickle, PrimitivesAndContainersRoundTrip) {
  auto d = PyValue::dict();
  d->set_item("none", PyValue::none());
  d->set_item("t", PyValue::from_bool(true));
  d->set_item("ints", PyValue::list({PyValue::from_int(0), PyValue::from_int(255), PyValue::from_int(65535),
                                     PyValue::from_int(-1), PyValue::from_int(1LL << 40), PyValue::from_int(INT64_MIN)}));
  d->set_item("f", PyValue::from_float(-2.25));
  d->set_item("s", PyValue::from_string("héllo"));
  d->set_item("b", PyValue::from_bytes(std::string("\x00\xff\x80", 3)));
  d->set_item("e", PyValue::from_bytes(""));
  d->set_item("tup", PyValue::tuple({PyValue::from_int(1), PyValue::from_int(2), PyValue::from_int(3), PyValue::from_int(4)}));
  d->set_item("set", PyValue::set({PyValue::from_int(9)}));
  d->set_item("arr", PyValue::array(torch::arange(6, at::kFloat).reshape({2, 3})));
  d->set_item("strs", PyValue::string_array({"ab", "c"}, {2}));
  PyValuePtr r = unpickle(pickle_dumps(d), "mem");
  ASSERT_TRUE(r->is(PyKind::Dict));
  EXPECT_TRUE(r->get("none")->is(PyKind::None));
  EXPECT_TRUE(r->get("t")->boolean);
  auto ints = r->get("ints");
  ASSERT_EQ(ints->items.size(), 6u);
  EXPECT_EQ(ints->items[2]->integer, 65535);
  EXPECT_EQ(ints->items[3]->integer, -1);
  EXPECT_EQ(ints->items[4]->integer, 1LL << 40);
  EXPECT_EQ(ints->items[5]->integer, INT64_MIN);
  EXPECT_EQ(r->get("f")->real, -2.25);
  EXPECT_EQ(r->get("s")->str(), "héllo");
  EXPECT_EQ(r->get("b")->bytes(), std::string("\x00\xff\x80", 3));
  EXPECT_EQ(r->get("e")->bytes(), "");
  EXPECT_EQ(r->get("tup")->items.size(), 4u);
  EXPECT_TRUE(r->get("set")->is(PyKind::Set));
  EXPECT_TRUE(torch::equal(r->get("arr")->tensor, torch::arange(6, at::kFloat).reshape({2, 3})));
  EXPECT_EQ(r->get("strs")->strings, (std::vector<std::string>{"ab", "c"}));
}

TEST(Pickle, SmplStructureRoundTrip) {
  std::string dir = smplcap::testing::temp_dir("pkl_smpl");
  std::map<std::string, at::Tensor> m{
      {"v_template", torch::randn({10, 3}, at::kDouble)},
      {"shapedirs", torch::randn({10, 3, 4}, at::kDouble)},
      {"posedirs", torch::randn({10, 3, 9}, at::kDouble)},
      {"J", torch::randn({4, 3}, at::kDouble)},
      {"weights", torch::rand({10, 4}, at::kDouble)},
      {"J_regressor", torch::rand({4, 10}, at::kDouble).mul(torch::rand({4, 10}).gt(0.7))},
      {"kintree_table", torch::tensor(std::vector<int64_t>{4294967295LL, 0, 1, 1, 0, 1, 2, 3}, at::kLong).reshape({2, 4})},
      {"f", torch::randint(0, 10, {5, 3}, at::kInt)},
  };
  std::string p = dir + "/model.pkl";
  write_array_dict(p, m);
  auto root = unpickle_file(p);
  EXPECT_EQ(root->get("v_template")->qualified_name(), "chumpy.ch Ch");
  EXPECT_EQ(root->get("J_regressor")->qualified_name(), "scipy.sparse.csc csc_matrix");
  EXPECT_TRUE(root->get("f")->is(PyKind::Array));
  EXPECT_EQ(root->get("bs_style")->str(), "lbs");
  EXPECT_EQ(root->get("bs_type")->str(), "lrotmin");
  auto st = root->get("v_template")->state;
  for (const char* k : {"x", "_dirty_vars", "_itr", "_make_dense", "_make_sparse", "_depends_on_deps"})
    EXPECT_TRUE(st->get(k)) << k;
  auto r = read_array_dict(p);
  EXPECT_EQ(r.size(), m.size());
  for (auto& [k, t] : m) {
    ASSERT_TRUE(r.count(k)) << k;
    EXPECT_TRUE(torch::equal(r[k], t)) << k;
  }
  // No temporary files left beside the output.
  size_t n = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) n += 1 + 0 * e.is_regular_file();
  EXPECT_EQ(n, 1u);
}

TEST(Pickle, ReadsPythonGeneratedPickles) {
  std::string dir = python_fixtures();
  if (dir.empty()) SMPLCAP_SKIP("/usr/bin/python3 with numpy/scipy not available (tests/io/make_pickles.py failed)");
  auto expected = read_npz(dir + "/expected.npz");
  for (int proto : {2, 4, 5}) {
    std::string p = dir + "/model_p" + std::to_string(proto) + ".pkl";
    auto r = read_array_dict(p);
    for (auto& [k, a] : expected) {
      ASSERT_TRUE(r.count(k)) << p << " " << k;
      EXPECT_TRUE(torch::equal(r[k].to(a.tensor.scalar_type()), a.tensor)) << p << " " << k;
      EXPECT_EQ(r[k].sizes(), a.tensor.sizes()) << k;
    }
    EXPECT_EQ(r["kintree_table"].scalar_type(), at::kLong);  // uint32 → int64
    EXPECT_EQ(r["kintree_table"][0][0].item<int64_t>(), 4294967295LL);
    EXPECT_EQ(r["weights"].scalar_type(), at::kFloat);
    EXPECT_FALSE(r.count("bs_style"));
    EXPECT_FALSE(r.count("names"));
    auto root = unpickle_file(p);
    EXPECT_EQ(root->get("bs_type")->str(), "lrotmin");
    EXPECT_EQ(root->get("names")->strings, (std::vector<std::string>{"pelvis", "left_hip"}));
    auto nested = root->get("nested");
    ASSERT_TRUE(nested && nested->is(PyKind::Dict));
    EXPECT_TRUE(nested->get("big")->big_int);
    EXPECT_EQ(nested->get("neg")->integer, -(1LL << 40));
    EXPECT_EQ(nested->get("a")->items.size(), 5u);
  }
}

TEST(Pickle, NumpyFilesFromPython) {
  std::string dir = python_fixtures();
  if (dir.empty()) SMPLCAP_SKIP("/usr/bin/python3 with numpy/scipy not available (tests/io/make_pickles.py failed)");
  NpyArray f = read_npy(dir + "/np_fortran.npy");
  EXPECT_TRUE(torch::equal(f.tensor, torch::arange(24, at::kFloat).reshape({2, 3, 4})));
  NpyArray b = read_npy(dir + "/np_bigendian.npy");
  EXPECT_TRUE(torch::equal(b.tensor, torch::arange(6, at::kDouble).reshape({2, 3})));
  auto s = read_npz(dir + "/np_strings.npz");
  EXPECT_EQ(s["u"].strings, (std::vector<std::string>{"ab", "c", "", "héllo"}));
  EXPECT_EQ(s["s"].strings, (std::vector<std::string>{"x", "yz"}));
  EXPECT_EQ(s["uf"].strings, (std::vector<std::string>{"a", "b", "c", "d", "e", "f"}));
}

TEST(Pickle, Python2StyleBinstring) {
  at::Tensor v = torch::randn({4, 3}, at::kDouble);
  at::Tensor d = torch::randn({5}, at::kDouble);
  std::string dir = smplcap::testing::temp_dir("pkl_py2");
  write_file_atomically(dir + "/py2.pkl", python2_style_pickle(v, d));
  auto r = read_array_dict(dir + "/py2.pkl");
  ASSERT_TRUE(r.count("v_template"));
  EXPECT_TRUE(torch::equal(r["v_template"], v));
  EXPECT_TRUE(torch::equal(r["data"], d));
  auto root = unpickle_file(dir + "/py2.pkl");
  EXPECT_EQ(root->get("bs_style")->str(), "lbs");
  EXPECT_TRUE(root->get("bs_style")->raw8);
}

TEST(Pickle, MaliciousGlobalsRefused) {
  // GLOBAL + REDUCE os.system
  std::string msg = expect_format_error([] { unpickle("cos\nsystem\n(S'echo hi'\ntR.", "evil.pkl"); });
  EXPECT_NE(msg.find("refusing to load global 'os system' from evil.pkl"), std::string::npos) << msg;
  EXPECT_NE(msg.find("only numpy/scipy/chumpy/torch data classes are allowed"), std::string::npos);
  // STACK_GLOBAL builtins.eval
  std::string p4 = std::string("\x80\x04\x8c\x08" "builtins\x8c\x04" "eval\x93\x8c\x03" "1+1\x85R.", 24);
  msg = expect_format_error([&] { unpickle(p4, "e.pkl"); });
  EXPECT_NE(msg.find("'builtins eval'"), std::string::npos) << msg;
  for (const char* g : {"cposix\nsystem\n", "csubprocess\nPopen\n", "c__builtin__\neval\n", "cbuiltins\ngetattr\n",
                        "cnumpy\nload\n", "ctorch\nload\n"}) {
    msg = expect_format_error([&] { unpickle("\x80\x02"s + g + ")R.", "x.pkl"); });
    EXPECT_NE(msg.find("refusing to load global"), std::string::npos) << g;
  }
  // INST opcode also goes through the allowlist.
  msg = expect_format_error([] { unpickle("(S'ls'\nios\nsystem\n.", "i.pkl"); });
  EXPECT_NE(msg.find("'os system'"), std::string::npos) << msg;
  // Persistent ids and extension codes are refused without a handler.
  EXPECT_THROW(unpickle("\x80\x02K\x01Q.", "p.pkl"), FormatError);
  EXPECT_THROW(unpickle("\x80\x02\x82\x01.", "x.pkl"), FormatError);

  // The same through the model-file reader, from files (what pickle.dumps writes for an object
  // whose __reduce__ returns (os.system, ('echo hi',)) at protocols 0 and 4, and builtins.eval).
  const std::string dir = smplcap::testing::temp_dir("evil_pickles");
  const std::map<std::string, std::string> evil{
      {"evil_system.pkl", "cposix\nsystem\np0\n(Vecho hi\np1\ntp2\nRp3\n."},
      {"evil_system_p4.pkl", std::string("\x80\x04\x95\x22\x00\x00\x00\x00\x00\x00\x00\x8c\x05posix\x94\x8c\x06system"
                                         "\x94\x93\x94\x8c\x07" "echo hi\x94\x85\x94R\x94.", 45)},
      {"evil_eval_p4.pkl", p4}};
  for (const auto& entry : evil) {
    const std::string& f = entry.first;  // (a structured binding cannot be captured in C++17)
    write_file_atomically(dir + "/" + f, entry.second);
    msg = expect_format_error([&] { read_array_dict(dir + "/" + f); });
    EXPECT_NE(msg.find("refusing to load global"), std::string::npos) << f << ": " << msg;
    EXPECT_NE(msg.find(f), std::string::npos) << msg;
  }
}

TEST(Pickle, ExtraGlobalsAndPersistentLoad) {
  UnpicklerOptions opts;
  opts.extra_globals()["torch FloatStorage"] = GlobalHandler{};
  GlobalHandler rebuild;
  rebuild.reduce = [](const PyValuePtr& args, const std::string&) {
    return PyValue::array(torch::full({static_cast<int64_t>(args->items.size())}, 1.0));
  };
  opts.extra_globals()["torch._utils _rebuild_tensor_v2"] = rebuild;
  int calls = 0;
  opts.persistent_load([&](const PyValuePtr& pid) {
    ++calls;
    EXPECT_TRUE(pid->is(PyKind::Tuple));
    return PyValue::from_string("storage");
  });
  // _rebuild_tensor_v2((persid ('storage', FloatStorage)), 0)
  std::string p = "\x80\x02" "ctorch._utils\n_rebuild_tensor_v2\n(X\x07\x00\x00\x00" "storagectorch\nFloatStorage\n\x86QK\x00tR."s;
  auto r = unpickle(p, "m.pth", opts);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(r->tensor.numel(), 2);
  UnpicklerOptions none;
  none.default_globals(false);
  EXPECT_THROW(unpickle(pickle_dumps(PyValue::array(torch::ones({2}))), "m", none), FormatError);
}

TEST(Pickle, TruncatedAtEveryCutPoint) {
  std::map<std::string, at::Tensor> m{{"v_template", torch::randn({3, 3}, at::kDouble)},
                                      {"J_regressor", torch::eye(3, at::kDouble)},
                                      {"f", torch::arange(6).reshape({2, 3})}};
  std::string dir = smplcap::testing::temp_dir("pkl_cut");
  write_array_dict(dir + "/m.pkl", m);
  std::string full = read_file(dir + "/m.pkl");
  for (size_t cut = 0; cut < full.size(); ++cut) {
    EXPECT_THROW(unpickle(full.substr(0, cut), "cut.pkl"), FormatError) << cut;
  }
  // Byte flips. A pickle has no checksum, so a flip inside a number's bytes or a key's letters can
  // only be read as what it now says. But every flip gives either a FormatError or arrays of the
  // original shapes: a flip in a shape, a length or an opcode that the reader accepted would show
  // as an array whose bytes do not match its shape, which must be refused. Never a crash or
  // another exception; a good share of the flips must be refused.
  int refused = 0, loaded = 0;
  for (size_t pos = 0; pos < full.size(); ++pos) {
    std::string bad = full;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x41);
    try {
      write_file_atomically(dir + "/flip.pkl", bad);
      auto got = read_array_dict(dir + "/flip.pkl");  // unwraps chumpy and scipy sparse as for SMPL files
      ++loaded;
      // (J_regressor is a scipy sparse matrix: a flipped row count is still a valid matrix.)
      for (const char* k : {"v_template", "f"})
        if (got.count(k)) EXPECT_EQ(got.at(k).sizes(), m.at(k).sizes()) << "flip at " << pos << " reshaped " << k;
    } catch (const FormatError&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused + loaded, static_cast<int>(full.size()));
  EXPECT_GT(refused, static_cast<int>(full.size()) / 4) << "few flips were caught";
}

TEST(Pickle, HostileStructuresDoNotCrash) {
  // Deep nesting: 200k nested lists is destroyed without recursion.
  std::string deep = "\x80\x02";
  for (int i = 0; i < 200000; ++i) deep += "]";
  for (int i = 0; i < 199999; ++i) deep += "a";
  deep += ".";
  auto v = unpickle(deep, "deep.pkl");
  EXPECT_TRUE(v->is(PyKind::List));
  v.reset();
  // Self-referencing list (memo): refused, not leaked (fuzz_regressions_test.cpp), huge claimed
  // lengths, bad memo keys, stack underflow.
  EXPECT_THROW(unpickle("\x80\x02]q\x00h\x00" "a."s, "cycle.pkl"), FormatError);
  EXPECT_THROW(unpickle(std::string("\x80\x04\x8e\xff\xff\xff\xff\xff\xff\xff\x7f", 11), "big.pkl"), FormatError);
  EXPECT_THROW(unpickle("\x80\x02h\x05.", "memo.pkl"), FormatError);
  EXPECT_THROW(unpickle("\x80\x02" "a.", "under.pkl"), FormatError);
  EXPECT_THROW(unpickle("\x80\x02(K\x01" "1" "0.", "markpop.pkl"), FormatError);
  EXPECT_THROW(unpickle("\x80\x09N.", "proto.pkl"), FormatError);
  EXPECT_THROW(unpickle("\xff", "op.pkl"), FormatError);
  // An ndarray whose data is shorter than its shape.
  auto a = PyValue::array(torch::ones({4}, at::kDouble));
  std::string s = pickle_dumps(a);
  auto pos = s.find("_shape");
  (void)pos;
  std::string lying = s;
  size_t k = lying.find("K\x04\x85");
  ASSERT_NE(k, std::string::npos);
  lying[k + 1] = '\x09';
  std::string msg = expect_format_error([&] { unpickle(lying, "short.pkl"); });
  EXPECT_NE(msg.find("short.pkl"), std::string::npos) << msg;
  // Sparse matrix with out-of-range indices → FormatError naming the key.
  auto sp = make_csc_matrix(torch::eye(3, at::kDouble));
  sp->state->get("indices")->tensor[0] = 7;
  auto d = PyValue::dict();
  d->set_item("J_regressor", sp);
  std::string dir = smplcap::testing::temp_dir("pkl_hostile");
  write_pickle(dir + "/sp.pkl", d);
  msg = expect_format_error([&] { read_array_dict(dir + "/sp.pkl"); });
  EXPECT_NE(msg.find("key 'J_regressor'"), std::string::npos) << msg;
}

TEST(ArrayDict, FormatsAndErrors) {
  std::string dir = smplcap::testing::temp_dir("array_dict");
  std::map<std::string, at::Tensor> m{{"v_template", torch::randn({5, 3}, at::kDouble)},
                                      {"J_regressor", torch::rand({2, 5}, at::kDouble)},
                                      {"f", torch::arange(6, at::kInt).reshape({2, 3})}};
  for (const char* ext : {".pkl", ".npz", ".h5", ".hdf5"}) {
    std::string p = dir + "/m" + ext;
    write_array_dict(p, m);
    auto r = read_array_dict(p);
    ASSERT_EQ(r.size(), m.size()) << ext;
    for (auto& [k, t] : m) EXPECT_TRUE(torch::equal(r[k], t)) << ext << " " << k;
  }
  ArrayDictWriteOptions o;
  o.compress(true);
  write_array_dict(dir + "/c.npz", m, o);
  EXPECT_EQ(read_array_dict(dir + "/c.npz").size(), 3u);
  EXPECT_EQ(read_npz(dir + "/m.npz")["bs_style"].strings, (std::vector<std::string>{"lbs"}));
  EXPECT_THROW(read_array_dict(dir + "/missing.pkl"), IoError);
  write_file_atomically(dir + "/m.txt", "x");
  std::string msg = expect_format_error([&] { read_array_dict(dir + "/m.txt"); });
  EXPECT_NE(msg.find(".pkl, .npz, .h5"), std::string::npos);
  EXPECT_THROW(write_array_dict(dir + "/m.json", m), FormatError);
  write_file_atomically(dir + "/list.pkl", pickle_dumps(PyValue::list()));
  EXPECT_THROW(read_array_dict(dir + "/list.pkl"), FormatError);
}

TEST(Pickle, ATextFileIsSaidNotToBeAPickle) {
  // A text file named .pkl used to give only "memo key 101 not defined (byte 2)".
  const std::string m = expect_format_error([] { unpickle("hello world\n", "notes.pkl"); });
  EXPECT_NE(m.find("notes.pkl"), std::string::npos) << m;
  EXPECT_NE(m.find("not a pickle? the file starts with 'hello wo'"), std::string::npos) << m;
  EXPECT_NE(m.find("0x80"), std::string::npos) << m;
  // Binary bytes are shown escaped; a damaged protocol-2 pickle keeps the plain opcode error.
  const std::string b = expect_format_error([] { unpickle(std::string("PK\x03\x04\xff", 5), "x.pkl"); });
  EXPECT_NE(b.find("'PK\\x03\\x04\\xff'"), std::string::npos) << b;
  const std::string p = expect_format_error([] { unpickle(std::string("\x80\x02h\x09", 4), "y.pkl"); });
  EXPECT_EQ(p.find("not a pickle?"), std::string::npos) << p;
}
