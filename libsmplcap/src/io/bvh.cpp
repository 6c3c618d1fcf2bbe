// SPDX-License-Identifier: BSD-3-Clause
// BVH reading, writing and forward kinematics (FORMATS.md §8).
#include "smplcap/io/bvh.h"

#include <torch/types.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

namespace {

constexpr const char* kChannelNames[6] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Index 0..5 into kChannelNames (case-insensitive), or -1.
int channel_index(std::string_view name) {
  const std::string l = lower(name);
  for (int k = 0; k < 6; ++k)
    if (l == lower(kChannelNames[k])) return k;
  return -1;
}


// Whitespace-separated tokens with their line numbers; `{` and `}` are tokens of their own even
// when they touch a name.
class Lexer {
 public:
  Lexer(const std::string& text, const std::string& what) : s_(text), what_(what) {}

  struct Token {
    std::string_view text;
    int line = 0;
  };

  // The next token (empty text at the end of the input).
  Token peek() {
    if (!has_peeked_) {
      peeked_ = scan();
      has_peeked_ = true;
    }
    return peeked_;
  }
  Token next() {
    Token t = peek();
    has_peeked_ = false;
    return t;
  }
  // The next token, which must exist; `expected` says what was wanted.
  Token need(const char* expected) {
    Token t = next();
    if (t.text.empty()) fail(line_, "unexpected end of file, expected ", expected);
    return t;
  }
  double number(const char* expected) {
    Token t = need(expected);
    double v = 0;
    if (!parse_double(t.text, &v)) fail(t.line, "expected ", expected, ", got '", t.text, "'");
    if (!std::isfinite(v)) fail(t.line, "expected ", expected, ", got '", t.text, "' (not a finite number)");
    return v;
  }
  int line() const { return line_; }
  /// Bytes not yet scanned (after the peeked token, if any).
  size_t remaining() const { return s_.size() - pos_; }

  template <typename... Args>
  [[noreturn]] void fail(int line, const Args&... args) const {
    throw FormatError(::smplcap::str(what_, ":", line, ": ", args...));
  }

  static bool parse_double(std::string_view t, double* v) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    if (t.empty()) return false;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), *v);
    return ec == std::errc() && p == t.data() + t.size();
  }

 private:
  Token scan() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos_;
      } else {
        break;
      }
    }
    if (pos_ >= s_.size()) return {std::string_view(), line_};
    const size_t start = pos_;
    if (s_[pos_] == '{' || s_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_])) && s_[pos_] != '{' &&
             s_[pos_] != '}')
        ++pos_;
    }
    return {std::string_view(s_).substr(start, pos_ - start), line_};
  }

  const std::string& s_;
  const std::string& what_;
  size_t pos_ = 0;
  int line_ = 1;
  Token peeked_;
  bool has_peeked_ = false;
};

bool keyword(std::string_view token, const char* kw) { return lower(token) == lower(kw); }

struct Parser {
  Lexer lex;
  Bvh bvh;

  Parser(const std::string& text, const std::string& what) : lex(text, what) {}

  // "Hips Zrotation": the joint and channel of column k of a frame line (file order).
  std::string channel_label(int64_t k) const {
    for (const BvhJoint& j : bvh.joints) {
      if (k < static_cast<int64_t>(j.channels.size())) return j.name + " " + j.channels[static_cast<size_t>(k)];
      k -= static_cast<int64_t>(j.channels.size());
    }
    return "?";
  }

  // After ROOT/JOINT: the name is every token up to `{` on the keyword's line.
  std::string joint_name(int line) {
    std::string name;
    while (true) {
      Lexer::Token t = lex.peek();
      if (t.text.empty() || t.line != line || t.text == "{") break;
      lex.next();
      if (!name.empty()) name += ' ';
      name += std::string(t.text);
    }
    if (name.empty()) lex.fail(line, "joint without a name");
    return name;
  }

  void open_brace(const std::string& owner) {
    Lexer::Token t = lex.need("'{'");
    if (t.text != "{") lex.fail(t.line, "expected '{' after ", owner, ", got '", t.text, "'");
  }

  std::array<double, 3> offset(const std::string& owner) {
    std::array<double, 3> o{};
    for (int k = 0; k < 3; ++k) o[static_cast<size_t>(k)] = lex.number(("3 OFFSET values of " + owner).c_str());
    return o;
  }

  // Deeper than any skeleton; bounds the recursion of joint() (a corrupt file must not overflow the stack).
  static constexpr int kMaxDepth = 1000;

  void joint(int parent, int line, int depth = 0) {
    if (depth >= kMaxDepth) lex.fail(line, "joints nested more than ", kMaxDepth, " levels deep");
    BvhJoint j;
    j.parent = parent;
    j.name = joint_name(line);
    const std::string owner = "joint '" + j.name + "'";
    open_brace(owner);
    const int index = static_cast<int>(bvh.joints.size());
    bvh.joints.push_back(j);
    bool has_offset = false, has_children = false, has_channels = false;
    while (true) {
      Lexer::Token t = lex.need(("'}' closing " + owner).c_str());
      if (t.text == "}") break;
      if (keyword(t.text, "OFFSET")) {
        bvh.joints[static_cast<size_t>(index)].offset = offset(owner);
        has_offset = true;
      } else if (keyword(t.text, "CHANNELS")) {
        if (has_channels) lex.fail(t.line, owner, " has a second CHANNELS line");
        if (has_children) lex.fail(t.line, owner, ": CHANNELS must come before the child joints");
        has_channels = true;
        Lexer::Token n = lex.need("the channel count");
        double count = -1;
        if (!Lexer::parse_double(n.text, &count) || count != std::floor(count) || count < 0 || count > 6)
          lex.fail(n.line, owner, ": channel count must be an integer 0..6, got '", n.text, "'");
        std::vector<std::string> channels;
        for (int c = 0; c < static_cast<int>(count); ++c) {
          Lexer::Token name = lex.need("a channel name");
          const int k = channel_index(name.text);
          if (k < 0)
            lex.fail(name.line, owner, ": unknown channel '", name.text,
                     "' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
          if (std::find(channels.begin(), channels.end(), kChannelNames[k]) != channels.end())
            lex.fail(name.line, owner, ": channel ", kChannelNames[k], " listed twice");
          channels.emplace_back(kChannelNames[k]);
        }
        bvh.joints[static_cast<size_t>(index)].channels = std::move(channels);
      } else if (keyword(t.text, "JOINT")) {
        has_children = true;
        joint(index, t.line, depth + 1);
      } else if (keyword(t.text, "End")) {
        Lexer::Token site = lex.need("'Site'");
        if (!keyword(site.text, "Site")) lex.fail(site.line, "expected 'End Site', got 'End ", site.text, "'");
        has_children = true;
        end_site(index, owner);
      } else {
        lex.fail(t.line, owner, ": expected OFFSET, CHANNELS, JOINT, End Site or '}', got '", t.text, "'");
      }
    }
    if (!has_offset) lex.fail(lex.line(), owner, " has no OFFSET");
  }

  void end_site(int parent, const std::string& owner) {
    const std::string what = "the End Site of " + owner;
    open_brace(what);
    BvhEndSite e;
    e.parent = parent;
    bool has_offset = false;
    while (true) {
      Lexer::Token t = lex.need(("'}' closing " + what).c_str());
      if (t.text == "}") break;
      if (!keyword(t.text, "OFFSET")) lex.fail(t.line, what, ": expected OFFSET or '}', got '", t.text, "'");
      e.offset = offset(what);
      has_offset = true;
    }
    if (!has_offset) lex.fail(lex.line(), what, " has no OFFSET");
    bvh.end_sites.push_back(e);
  }

  void run() {
    Lexer::Token t = lex.need("HIERARCHY");
    if (!keyword(t.text, "HIERARCHY")) lex.fail(t.line, "expected HIERARCHY, got '", t.text, "'");
    while (true) {
      t = lex.need("ROOT or MOTION");
      if (keyword(t.text, "ROOT")) {
        joint(-1, t.line);
      } else if (keyword(t.text, "MOTION")) {
        break;
      } else {
        lex.fail(t.line, "expected ROOT or MOTION, got '", t.text, "'");
      }
    }
    if (bvh.joints.empty()) lex.fail(t.line, "MOTION before any ROOT joint");
    // "Frames: N" (also "Frames : N").
    t = lex.need("'Frames:'");
    if (!keyword(t.text, "Frames:")) {
      if (!keyword(t.text, "Frames")) lex.fail(t.line, "expected 'Frames:', got '", t.text, "'");
      if (lex.peek().text == ":") lex.next();
    }
    Lexer::Token n = lex.need("the frame count");
    double frames = -1;
    // At most 2^53 (also refuses inf, which would be undefined behaviour in the int64 cast below).
    if (!Lexer::parse_double(n.text, &frames) || frames < 0 || frames != std::floor(frames) || !(frames <= 0x1p53))
      lex.fail(n.line, "expected a frame count after 'Frames:', got '", n.text, "'");
    // "Frame Time: s" (also "Frame Time : s").
    t = lex.need("'Frame Time:'");
    Lexer::Token t2 = lex.need("'Frame Time:'");
    if (!keyword(t.text, "Frame") || !(keyword(t2.text, "Time:") || keyword(t2.text, "Time")))
      lex.fail(t.line, "expected 'Frame Time:', got '", t.text, " ", t2.text, "'");
    if (keyword(t2.text, "Time") && lex.peek().text == ":") lex.next();
    const Lexer::Token ft = lex.peek();
    bvh.frame_time = lex.number("the frame time (seconds) after 'Frame Time:'");
    // A frame time of 0 or less gives every frame the same (or a negative) time stamp.
    if (!(bvh.frame_time > 0))
      lex.fail(ft.line, "the frame time after 'Frame Time:' must be > 0 seconds, got '", ft.text, "'");
    const int64_t C = bvh.num_channels();
    bvh.num_frames = static_cast<int64_t>(frames);
    // Nothing is allocated from the declared frame count: the values grow with the data present
    // (a value takes at least 2 bytes), and a skeleton without channels has one line per frame.
    const size_t left = lex.remaining();
    if (C == 0 && static_cast<uint64_t>(bvh.num_frames) > left)
      lex.fail(n.line, "'Frames: ", bvh.num_frames, "' but only ", left, " bytes follow for the (empty) frame lines");
    int64_t declared = 0;
    if (__builtin_mul_overflow(bvh.num_frames, C, &declared)) declared = INT64_MAX;
    std::vector<double> values;
    values.reserve(static_cast<size_t>(std::min<uint64_t>(static_cast<uint64_t>(declared), left / 2 + 1)));
    // A skeleton without channels has empty frame lines: nothing to read.
    for (int64_t f = 0; C > 0 && f < bvh.num_frames; ++f) {
      Lexer::Token first = lex.peek();
      if (first.text.empty())
        lex.fail(first.line, "'Frames: ", bvh.num_frames, "' but the file ends after ", f, " frame lines");
      int64_t k = 0;
      while (true) {
        Lexer::Token v = lex.peek();
        if (v.text.empty() || v.line != first.line) break;
        lex.next();
        if (k >= C) lex.fail(v.line, "frame ", f, " has more than the ", C, " values the HIERARCHY declares");
        double x = 0;
        if (!Lexer::parse_double(v.text, &x))
          lex.fail(v.line, "frame ", f, ", channel ", k, ": not a number: '", v.text, "'");
        if (!std::isfinite(x))
          lex.fail(v.line, "frame ", f, ", channel ", k, " (", channel_label(k), "): not a finite number: '", v.text,
                   "'");
        values.push_back(x);
        ++k;
      }
      if (k != C)
        lex.fail(first.line, "frame ", f, " has ", k, " values, expected ", C, " (the channels of the HIERARCHY)");
    }
    bvh.motion = torch::empty({bvh.num_frames, C}, torch::kDouble);
    if (!values.empty()) std::memcpy(bvh.motion.data_ptr<double>(), values.data(), values.size() * sizeof(double));
    Lexer::Token rest = lex.peek();
    if (!rest.text.empty())
      lex.fail(rest.line, "data after the ", bvh.num_frames, " frames that 'Frames:' announces: '", rest.text, "'");
    // Canonical end-site order: by parent joint, file order within one joint.
    std::stable_sort(bvh.end_sites.begin(), bvh.end_sites.end(),
                     [](const BvhEndSite& a, const BvhEndSite& b) { return a.parent < b.parent; });
  }
};

void append_number(std::string& out, double v, int precision) {
  char buf[64];
  std::to_chars_result r = precision < 0
                               ? std::to_chars(buf, buf + sizeof(buf), v)
                               : std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, precision);
  SMPLCAP_CHECK(r.ec == std::errc(), ConfigError, "write_bvh: cannot format the number ", v);
  out.append(buf, r.ptr);
}

}  // namespace

int64_t Bvh::num_channels() const {
  int64_t c = 0;
  for (const auto& j : joints) c += static_cast<int64_t>(j.channels.size());
  return c;
}

std::vector<int64_t> Bvh::channel_offsets() const {
  std::vector<int64_t> out;
  int64_t c = 0;
  for (const auto& j : joints) {
    out.push_back(c);
    c += static_cast<int64_t>(j.channels.size());
  }
  return out;
}

int Bvh::find_joint(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == name) return static_cast<int>(j);
  return -1;
}

void Bvh::validate(const std::string& what) const {
  SMPLCAP_CHECK(!joints.empty(), ConfigError, what, ": a BVH needs at least one joint");
  // Depth-first order: each joint's parent is the previous joint or one of its ancestors.
  for (size_t j = 0; j < joints.size(); ++j) {
    const BvhJoint& b = joints[j];
    SMPLCAP_CHECK(!b.name.empty() && b.name.find_first_of("{}\r\n") == std::string::npos, ConfigError, what, ": joint ",
                  j, " has an empty name or one with braces / line breaks: '", b.name, "'");
    SMPLCAP_CHECK(b.parent >= -1 && b.parent < static_cast<int>(j), ConfigError, what, ": joint ", j, " ('", b.name,
                  "') has parent ", b.parent, ", expected -1 or an earlier joint");
    if (j == 0) {
      SMPLCAP_CHECK(b.parent == -1, ConfigError, what, ": joint 0 ('", b.name, "') must be a root (parent -1)");
    } else if (b.parent >= 0) {
      int a = static_cast<int>(j) - 1;
      while (a >= 0 && a != b.parent) a = joints[static_cast<size_t>(a)].parent;
      SMPLCAP_CHECK(a == b.parent, ConfigError, what, ": joints are not in depth-first order: joint ", j, " ('", b.name,
                    "') has parent ", b.parent, ", which is not an ancestor of joint ", j - 1);
    }
    std::vector<std::string> seen;
    for (const auto& c : b.channels) {
      const int k = channel_index(c);
      SMPLCAP_CHECK(k >= 0 && c == kChannelNames[k], ConfigError, what, ": joint '", b.name, "': unknown channel '", c,
                    "' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
      SMPLCAP_CHECK(std::find(seen.begin(), seen.end(), c) == seen.end(), ConfigError, what, ": joint '", b.name,
                    "': channel ", c, " listed twice");
      seen.push_back(c);
    }
  }
  for (size_t e = 0; e < end_sites.size(); ++e) {
    SMPLCAP_CHECK(end_sites[e].parent >= 0 && end_sites[e].parent < static_cast<int>(joints.size()), ConfigError, what,
                  ": end site ", e, " has parent ", end_sites[e].parent, ", expected a joint index");
    SMPLCAP_CHECK(e == 0 || end_sites[e - 1].parent <= end_sites[e].parent, ConfigError, what,
                  ": end sites must be ordered by parent joint");
  }
  SMPLCAP_CHECK(num_frames >= 0, ConfigError, what, ": num_frames is ", num_frames);
  const std::vector<int64_t> shape{num_frames, num_channels()};
  SMPLCAP_CHECK(motion.defined() ? motion.sizes().vec() == shape : num_frames * num_channels() == 0, ConfigError, what,
                ": motion has shape ", motion.defined() ? ::smplcap::str(motion.sizes()) : std::string("(undefined)"),
                ", expected [num_frames, num_channels] = ", c10::IntArrayRef(shape));
}

Bvh parse_bvh(const std::string& text, const std::string& what) {
  Parser p(text, what);
  p.run();
  p.bvh.source = what;
  return std::move(p.bvh);
}

Bvh read_bvh(const std::string& path) { return parse_bvh(read_file(path), path); }

std::string format_bvh(const Bvh& bvh, const BvhWriteOptions& options) {
  bvh.validate(bvh.source.empty() ? "format_bvh" : bvh.source);
  std::string out = "HIERARCHY\n";
  const int J = static_cast<int>(bvh.joints.size());
  std::vector<std::vector<int>> children(static_cast<size_t>(J));
  for (int j = 0; j < J; ++j)
    if (bvh.joints[static_cast<size_t>(j)].parent >= 0)
      children[static_cast<size_t>(bvh.joints[static_cast<size_t>(j)].parent)].push_back(j);
  auto offset_line = [&](const std::string& indent, const std::array<double, 3>& o) {
    out += indent + "OFFSET";
    for (double v : o) {
      out += ' ';
      append_number(out, v, options.precision());
    }
    out += '\n';
  };
  // Depth-first: validate() guarantees this visits joints in index order.
  auto emit = [&](auto&& self, int j, int depth) -> void {
    const BvhJoint& b = bvh.joints[static_cast<size_t>(j)];
    const std::string ind(static_cast<size_t>(depth), '\t'), in1 = ind + '\t';
    out += ind + (b.parent < 0 ? "ROOT " : "JOINT ") + b.name + "\n" + ind + "{\n";
    offset_line(in1, b.offset);
    out += in1 + "CHANNELS " + std::to_string(b.channels.size());
    for (const auto& c : b.channels) out += " " + c;
    out += '\n';
    for (int c : children[static_cast<size_t>(j)]) self(self, c, depth + 1);
    for (const auto& e : bvh.end_sites) {
      if (e.parent != j) continue;
      out += in1 + "End Site\n" + in1 + "{\n";
      offset_line(in1 + '\t', e.offset);
      out += in1 + "}\n";
    }
    out += ind + "}\n";
  };
  for (int j = 0; j < J; ++j)
    if (bvh.joints[static_cast<size_t>(j)].parent < 0) emit(emit, j, 0);
  out += "MOTION\nFrames: " + std::to_string(bvh.num_frames) + "\nFrame Time: ";
  append_number(out, bvh.frame_time, -1);
  out += '\n';
  const int64_t C = bvh.num_channels();
  if (bvh.num_frames > 0 && C > 0) {
    at::Tensor m = bvh.motion.to(torch::kCPU, torch::kDouble).contiguous();
    const double* p = m.data_ptr<double>();
    out.reserve(out.size() + static_cast<size_t>(bvh.num_frames * C * 12));
    for (int64_t f = 0; f < bvh.num_frames; ++f) {
      for (int64_t c = 0; c < C; ++c) {
        if (c) out += ' ';
        append_number(out, p[f * C + c], options.precision());
      }
      out += '\n';
    }
  } else {
    for (int64_t f = 0; f < bvh.num_frames; ++f) out += '\n';
  }
  return out;
}

void write_bvh(const Bvh& bvh, const std::string& path, const BvhWriteOptions& options) {
  bvh.validate(path);
  write_file_atomically(path, format_bvh(bvh, options));
}

}  // namespace smplcap::io
