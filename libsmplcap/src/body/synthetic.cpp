// SPDX-License-Identifier: BSD-3-Clause
// The synthetic SMPL-format body model (docs/synthetic_model.md). Every array is designed here from
// a handful of tube profiles; nothing is fitted to or copied from SMPL.
#include "smplcap/body/synthetic.h"

#include <torch/types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"

namespace smplcap::body {
namespace {

constexpr int kJ = 24;
constexpr int kNumVertices = 6890;
constexpr int kNumFaces = 13776;
constexpr int kPoseDim = 9 * (kJ - 1);
constexpr int64_t kMaxBetas = 300;
constexpr double kPi = 3.14159265358979323846;

// SMPL's kinematic tree (FORMATS.md §6) and its left/right flip permutation: body/joint_sets.h's tables.
int parent_of(int j) { return static_cast<int>(smpl_parents()[static_cast<size_t>(j)]); }
int mirror_of(int j) { return static_cast<int>(smpl_flip_permutation()[static_cast<size_t>(j)]); }

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(double k, V3 a) { return {k * a.x, k * a.y, k * a.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double norm(V3 a) { return std::sqrt(dot(a, a)); }
V3 normalized(V3 a) {
  double n = norm(a);
  return n > 0 ? (1.0 / n) * a : V3{};
}
double comp(V3 a, int d) { return d == 0 ? a.x : (d == 1 ? a.y : a.z); }

double smoothstep01(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
// 0 at x = a, 1 at x = b (either order), C1.
double ramp(double a, double b, double x) { return smoothstep01((x - a) / (b - a)); }
// C1 version of clamp(u, 0, 1): linear in the middle, quadratic blends of half-width w at 0 and 1.
double soft_clamp01(double u, double w) {
  auto soft_relu = [w](double x) {
    if (x <= -w) return 0.0;
    if (x >= w) return x;
    return (x + w) * (x + w) / (4.0 * w);
  };
  return soft_relu(u) - soft_relu(u - 1.0);
}

// --- Part definitions ------------------------------------------------------------------------
// Each part is a generalized cylinder along a unit axis e: cross-sections perpendicular to e are
// ellipses with semi-axes r1 (along a1) and r2 (along a2 = e × a1, so (a1, a2, e) is right-handed
// and rings run counter-clockwise about e), centred on a piecewise-linear centre curve through the
// keys. The first and last keys are the poles; the radii are rounded to zero over cap0 / cap1.

enum class Kind { Torso, Head, Leg, Arm, Foot };

struct Key {
  V3 c;
  double r1, r2;
  int joint = -1;  // ≥ 0: a ring is placed exactly here and regresses this joint
};

struct PartDef {
  std::string name;
  Kind kind;
  int side;  // +1 subject's left (x > 0), −1 right, 0 midline
  V3 e, a1;
  std::vector<Key> keys;
  double cap0, cap1;
  int S, R;                     // segments per ring, rings (vertices = S·R + 2)
  std::vector<int> chain;       // skinning joints along e; chain[i>0] has a key (its joint centre)
  std::vector<double> widths;   // half-width of the blend window at each chain[i>0]
};

// Left-side and midline parts in metres, SMPL frame (y up, +z front, +x subject's left). Joint
// centres follow the proportions of an average adult (pelvis ≈ (0, −0.22, 0), soles at −1.16,
// crown at +0.545) and sit on the centre curve, so a ring's centroid is exactly the joint.
std::vector<PartDef> left_and_mid_parts() {
  std::vector<PartDef> p;
  // Torso: crotch to the shoulder dome, which the neck and the arms come out of.
  p.push_back({"torso", Kind::Torso, 0, {0, 1, 0}, {1, 0, 0},
               {{{0, -0.38, 0.0}, 0.160, 0.105},
                {{0, -0.30, 0.0}, 0.165, 0.108},
                {{0, -0.22, 0.0}, 0.160, 0.104, 0},
                {{0, -0.10, 0.0}, 0.145, 0.098, 3},
                {{0, -0.05, 0.005}, 0.138, 0.096},
                {{0, 0.03, 0.0}, 0.145, 0.100, 6},
                {{0, 0.09, -0.005}, 0.155, 0.105, 9},
                {{0, 0.17, -0.01}, 0.165, 0.102},
                {{0, 0.22, -0.015}, 0.170, 0.092},
                {{0, 0.31, -0.015}, 0.170, 0.090}},
               0.09, 0.11, 46, 38, {0, 3, 6, 9}, {0.05, 0.025, 0.025}});
  // Neck and head: one tube, the jaw where it widens; a nose is added on top (see build()).
  p.push_back({"head", Kind::Head, 0, {0, 1, 0}, {1, 0, 0},
               {{{0, 0.20, -0.02}, 0.055, 0.055},
                {{0, 0.25, -0.02}, 0.056, 0.058},
                {{0, 0.29, -0.015}, 0.054, 0.056, 12},
                {{0, 0.33, -0.005}, 0.055, 0.060},
                {{0, 0.37, 0.01}, 0.068, 0.082, 15},
                {{0, 0.40, 0.015}, 0.076, 0.094},
                {{0, 0.45, 0.01}, 0.080, 0.098},
                {{0, 0.50, 0.0}, 0.077, 0.094},
                {{0, 0.545, 0.0}, 0.072, 0.090}},
               0.03, 0.075, 34, 25, {9, 12, 15}, {0.03, 0.03}});
  // Leg: from inside the pelvis to inside the foot; e points down.
  p.push_back({"left_leg", Kind::Leg, 1, {0, -1, 0}, {1, 0, 0},
               {{{0.080, -0.17, 0.0}, 0.070, 0.078},
                {{0.075, -0.31, 0.0}, 0.072, 0.082, 1},
                {{0.080, -0.42, 0.005}, 0.070, 0.078},
                {{0.088, -0.55, 0.005}, 0.061, 0.067},
                {{0.095, -0.68, 0.0}, 0.050, 0.052, 4},
                {{0.093, -0.80, -0.01}, 0.049, 0.056},
                {{0.090, -0.98, -0.01}, 0.037, 0.040},
                {{0.088, -1.10, -0.01}, 0.034, 0.036, 7},
                {{0.088, -1.145, -0.01}, 0.034, 0.036}},
               0.06, 0.03, 24, 44, {0, 1, 4, 7}, {0.05, 0.06, 0.03}});
  // Arm, horizontal along +x (T-pose, palm down), ending in a flat mitten hand.
  p.push_back({"left_arm", Kind::Arm, 1, {1, 0, 0}, {0, 1, 0},
               {{{0.03, 0.205, -0.01}, 0.045, 0.045},
                {{0.075, 0.21, -0.01}, 0.048, 0.048, 13},
                {{0.175, 0.225, -0.015}, 0.052, 0.050, 16},
                {{0.30, 0.22, -0.015}, 0.043, 0.045},
                {{0.43, 0.215, -0.02}, 0.035, 0.038, 18},
                {{0.52, 0.218, -0.02}, 0.036, 0.040},
                {{0.685, 0.22, -0.02}, 0.022, 0.028, 20},
                {{0.77, 0.215, -0.02}, 0.014, 0.045, 22},
                {{0.83, 0.212, -0.02}, 0.011, 0.040},
                {{0.87, 0.21, -0.02}, 0.009, 0.035}},
               0.04, 0.04, 22, 39, {13, 16, 18, 20, 22}, {0.04, 0.05, 0.03, 0.02}});
  // Foot: heel to toe along +z with a flat sole at y = −1.16.
  p.push_back({"left_foot", Kind::Foot, 1, {0, 0, 1}, {1, 0, 0},
               {{{0.088, -1.118, -0.075}, 0.035, 0.042},
                {{0.088, -1.118, -0.04}, 0.036, 0.042},
                {{0.092, -1.112, 0.00}, 0.040, 0.048},
                {{0.103, -1.125, 0.06}, 0.045, 0.035},
                {{0.112, -1.135, 0.11}, 0.047, 0.025, 10},
                {{0.118, -1.140, 0.16}, 0.042, 0.020},
                {{0.120, -1.142, 0.19}, 0.040, 0.018}},
               0.035, 0.035, 16, 14, {7, 10}, {0.03}});
  return p;
}

PartDef mirrored(PartDef d) {
  d.name.replace(0, 4, "right");
  d.side = -1;
  d.e.x = -d.e.x;
  for (auto& k : d.keys) {
    k.c.x = -k.c.x;
    if (k.joint >= 0) k.joint = mirror_of(k.joint);
  }
  for (auto& j : d.chain) j = mirror_of(j);
  return d;
}

// Vertex order: torso, head, legs, arms, feet (left before right).
std::vector<PartDef> all_parts() {
  auto lm = left_and_mid_parts();
  std::vector<PartDef> p = {lm[0], lm[1], lm[2], mirrored(lm[2]), lm[3], mirrored(lm[3]), lm[4], mirrored(lm[4])};
  return p;
}

// --- Profiles ----------------------------------------------------------------------------------

// Radii are interpolated with monotone cubic Hermite (PCHIP) so bulges never overshoot the keys;
// the centre is linear between keys so a joint key lies exactly on it.
struct Profile {
  V3 e, a1, a2;
  std::vector<double> s, r1, r2, m1, m2;
  std::vector<V3> c;
  double cap0, cap1;

  double s0() const { return s.front(); }
  double s1() const { return s.back(); }

  static std::vector<double> pchip_slopes(const std::vector<double>& x, const std::vector<double>& y) {
    const size_t n = x.size();
    std::vector<double> m(n, 0.0);
    for (size_t k = 1; k + 1 < n; ++k) {
      double h0 = x[k] - x[k - 1], h1 = x[k + 1] - x[k];
      double d0 = (y[k] - y[k - 1]) / h0, d1 = (y[k + 1] - y[k]) / h1;
      if (d0 * d1 <= 0) continue;
      double w1 = 2 * h1 + h0, w2 = h1 + 2 * h0;
      m[k] = (w1 + w2) / (w1 / d0 + w2 / d1);
    }
    return m;
  }

  explicit Profile(const PartDef& d) : e(d.e), a1(d.a1), a2(cross(d.e, d.a1)), cap0(d.cap0), cap1(d.cap1) {
    for (const auto& k : d.keys) {
      s.push_back(dot(e, k.c));
      c.push_back(k.c);
      r1.push_back(k.r1);
      r2.push_back(k.r2);
    }
    for (size_t k = 1; k < s.size(); ++k) {
      if (!(s[k] > s[k - 1])) throw std::logic_error("synthetic model: keys of " + d.name + " not increasing");
    }
    m1 = pchip_slopes(s, r1);
    m2 = pchip_slopes(s, r2);
  }

  size_t segment(double t) const {
    size_t k = 0;
    while (k + 2 < s.size() && t > s[k + 1]) ++k;
    return k;
  }
  V3 centre(double t) const {
    size_t k = segment(t);
    double u = std::clamp((t - s[k]) / (s[k + 1] - s[k]), 0.0, 1.0);
    return c[k] + u * (c[k + 1] - c[k]);
  }
  double cap(double t) const {
    double f = 1.0;
    double d0 = t - s0(), d1 = s1() - t;
    if (d0 <= 0 || d1 <= 0) return 0.0;
    // Elliptic rounding: a quarter ellipse of length cap meets the pole with a vertical tangent.
    if (d0 < cap0) f *= std::sqrt(std::max(0.0, 1.0 - std::pow(1.0 - d0 / cap0, 2)));
    if (d1 < cap1) f *= std::sqrt(std::max(0.0, 1.0 - std::pow(1.0 - d1 / cap1, 2)));
    return f;
  }
  std::pair<double, double> radii(double t) const {
    size_t k = segment(t);
    double h = s[k + 1] - s[k];
    double u = std::clamp((t - s[k]) / h, 0.0, 1.0);
    double h00 = 2 * u * u * u - 3 * u * u + 1, h10 = u * u * u - 2 * u * u + u;
    double h01 = -2 * u * u * u + 3 * u * u, h11 = u * u * u - u * u;
    double f = cap(t);
    double q1 = h00 * r1[k] + h10 * h * m1[k] + h01 * r1[k + 1] + h11 * h * m1[k + 1];
    double q2 = h00 * r2[k] + h10 * h * m2[k] + h01 * r2[k + 1] + h11 * h * m2[k + 1];
    return {f * q1, f * q2};
  }
  // Normalised elliptic radius² of p in this tube's cross-section (< 1 inside), +inf off the ends.
  double inside_measure(V3 p) const {
    double t = dot(e, p);
    if (t <= s0() || t >= s1()) return std::numeric_limits<double>::infinity();
    auto [q1, q2] = radii(t);
    if (q1 <= 1e-9 || q2 <= 1e-9) return std::numeric_limits<double>::infinity();
    V3 d = p - centre(t);
    double u = dot(d, a1) / q1, v = dot(d, a2) / q2;
    return u * u + v * v;
  }
};

// Ring positions along s: a ring exactly at every joint key, the other rings spread at roughly
// equal meridian arc length (so the rounded caps get as many rings as their length needs).
std::vector<double> ring_positions(const Profile& pr, const PartDef& d) {
  constexpr int M = 4000;
  std::vector<double> ss(M + 1), L(M + 1, 0.0);
  double prev_r = 0;
  for (int i = 0; i <= M; ++i) {
    ss[i] = pr.s0() + (pr.s1() - pr.s0()) * i / M;
    auto [q1, q2] = pr.radii(ss[i]);
    double r = 0.5 * (q1 + q2);
    if (i > 0) L[i] = L[i - 1] + std::hypot(ss[i] - ss[i - 1], r - prev_r);
    prev_r = r;
  }
  auto arc_at = [&](double t) {
    double f = (t - pr.s0()) / (pr.s1() - pr.s0()) * M;
    int i = std::clamp(static_cast<int>(std::floor(f)), 0, M - 1);
    return L[i] + (f - i) * (L[i + 1] - L[i]);
  };
  auto s_at_arc = [&](double a) {
    size_t i = std::upper_bound(L.begin(), L.end(), a) - L.begin();
    i = std::clamp<size_t>(i, 1, M);
    double u = (a - L[i - 1]) / std::max(1e-15, L[i] - L[i - 1]);
    return ss[i - 1] + u * (ss[i] - ss[i - 1]);
  };
  std::vector<double> bounds = {pr.s0()};
  for (const auto& k : d.keys) {
    if (k.joint >= 0) bounds.push_back(dot(pr.e, k.c));
  }
  bounds.push_back(pr.s1());
  const size_t nint = bounds.size() - 1;
  // Interval i gets k_i ≥ 1 gaps (k_i − 1 free rings); Σ k_i = R + 1. Largest remainder.
  std::vector<double> len(nint), q(nint);
  double total = 0;
  for (size_t i = 0; i < nint; ++i) total += len[i] = arc_at(bounds[i + 1]) - arc_at(bounds[i]);
  std::vector<int> k(nint);
  int sum = 0;
  for (size_t i = 0; i < nint; ++i) {
    q[i] = (d.R + 1) * len[i] / total;
    k[i] = std::max(1, static_cast<int>(std::floor(q[i])));
    sum += k[i];
  }
  while (sum != d.R + 1) {
    size_t best = 0;
    double best_v = 0;
    bool found = false;
    for (size_t i = 0; i < nint; ++i) {
      double v = q[i] - k[i];
      if (sum < d.R + 1 ? (!found || v > best_v) : (k[i] > 1 && (!found || v < best_v))) {
        best = i, best_v = v, found = true;
      }
    }
    if (!found) throw std::logic_error("synthetic model: too few rings for " + d.name);
    k[best] += sum < d.R + 1 ? 1 : -1;
    sum += sum < d.R + 1 ? 1 : -1;
  }
  std::vector<double> rings;
  for (size_t i = 0; i < nint; ++i) {
    double a0 = arc_at(bounds[i]);
    for (int t = 1; t < k[i]; ++t) rings.push_back(s_at_arc(a0 + len[i] * t / k[i]));
    if (i + 1 < nint) rings.push_back(bounds[i + 1]);
  }
  if (static_cast<int>(rings.size()) != d.R) throw std::logic_error("synthetic model: ring count");
  return rings;
}

// --- The mesh ------------------------------------------------------------------------------------

struct VertexInfo {
  int part;
  int ring;  // −1 / R for the poles
  int seg;
  double s;
  V3 centre;  // ring centre (the pole itself for poles)
};

struct Face {
  int64_t a, b, c;
};

struct Mesh {
  std::vector<PartDef> defs;
  std::vector<Profile> profiles;
  std::vector<std::vector<double>> ring_s;
  std::vector<V3> pos;
  std::vector<V3> normal;  // area-weighted vertex normals of the part's own closed surface
  std::vector<VertexInfo> info;
  std::vector<int64_t> first_vertex;
  std::vector<std::vector<Face>> part_faces;
  std::vector<Face> connectors;
  std::vector<SyntheticPart> layout;

  int64_t vid(int part, int ring, int seg) const {
    const auto& d = defs[part];
    if (ring < 0) return first_vertex[part];
    if (ring >= d.R) return first_vertex[part] + 1 + static_cast<int64_t>(d.R) * d.S;
    return first_vertex[part] + 1 + static_cast<int64_t>(ring) * d.S + ((seg % d.S) + d.S) % d.S;
  }
  int part_of(const std::string& name) const {
    for (size_t i = 0; i < defs.size(); ++i) {
      if (defs[i].name == name) return static_cast<int>(i);
    }
    throw std::logic_error("synthetic model: no part " + name);
  }
  int ring_of_joint(int part, int joint) const {
    const auto& pr = profiles[part];
    for (const auto& k : defs[part].keys) {
      if (k.joint != joint) continue;
      double t = dot(pr.e, k.c);
      for (int r = 0; r < defs[part].R; ++r) {
        if (ring_s[part][r] == t) return r;
      }
    }
    throw std::logic_error("synthetic model: no ring for joint");
  }
  int nearest_ring(int part, double t) const {
    int best = 0;
    for (int r = 1; r < defs[part].R; ++r) {
      if (std::abs(ring_s[part][r] - t) < std::abs(ring_s[part][best] - t)) best = r;
    }
    return best;
  }
};

// Compactly supported bump (1 − u²)², exactly zero for |u| ≥ 1 so it leaves joint rings alone.
double bump(double u2) { return u2 >= 1.0 ? 0.0 : (1.0 - u2) * (1.0 - u2); }

void build_parts(Mesh& m) {
  m.defs = all_parts();
  for (const auto& d : m.defs) m.profiles.emplace_back(d);
  const int P = static_cast<int>(m.defs.size());
  int64_t nv = 0;
  for (int p = 0; p < P; ++p) {
    m.first_vertex.push_back(nv);
    nv += static_cast<int64_t>(m.defs[p].R) * m.defs[p].S + 2;
  }
  if (nv != kNumVertices) throw std::logic_error("synthetic model: vertex budget is not 6890");
  m.pos.resize(nv);
  m.info.resize(nv);
  for (int p = 0; p < P; ++p) {
    const auto& d = m.defs[p];
    const auto& pr = m.profiles[p];
    m.ring_s.push_back(ring_positions(pr, d));
    m.pos[m.vid(p, -1, 0)] = pr.centre(pr.s0());
    m.info[m.vid(p, -1, 0)] = {p, -1, 0, pr.s0(), pr.centre(pr.s0())};
    m.pos[m.vid(p, d.R, 0)] = pr.centre(pr.s1());
    m.info[m.vid(p, d.R, 0)] = {p, d.R, 0, pr.s1(), pr.centre(pr.s1())};
    for (int r = 0; r < d.R; ++r) {
      const double t = m.ring_s[p][r];
      const V3 c = pr.centre(t);
      auto [q1, q2] = pr.radii(t);
      for (int j = 0; j < d.S; ++j) {
        // Uniform angles: the ring's centroid is exactly its centre, which J_regressor relies on.
        double th = 2.0 * kPi * j / d.S;
        V3 v = c + (q1 * std::cos(th)) * pr.a1 + (q2 * std::sin(th)) * pr.a2;
        if (d.kind == Kind::Head) {
          // Nose: a forward bump on the face, compact so the head and neck rings stay centred.
          double front = ramp(0.5, 0.9, (v.z - c.z) / q2);
          double u2 = std::pow(v.x / 0.02, 2) + std::pow((v.y - 0.425) / 0.03, 2);
          v.z += 0.018 * front * bump(u2);
        }
        m.pos[m.vid(p, r, j)] = v;
        m.info[m.vid(p, r, j)] = {p, r, j, t, c};
      }
    }
    // Faces (outward: see the orientation note at PartDef).
    std::vector<Face> f;
    for (int j = 0; j < d.S; ++j) f.push_back({m.vid(p, -1, 0), m.vid(p, 0, j + 1), m.vid(p, 0, j)});
    for (int r = 0; r + 1 < d.R; ++r) {
      for (int j = 0; j < d.S; ++j) {
        int64_t A = m.vid(p, r, j), B = m.vid(p, r, j + 1), C = m.vid(p, r + 1, j + 1), D = m.vid(p, r + 1, j);
        f.push_back({A, B, C});
        f.push_back({A, C, D});
      }
    }
    for (int j = 0; j < d.S; ++j) f.push_back({m.vid(p, d.R, 0), m.vid(p, d.R - 1, j), m.vid(p, d.R - 1, j + 1)});
    m.part_faces.push_back(std::move(f));
  }
  m.normal.assign(nv, V3{});
  for (const auto& fs : m.part_faces) {
    for (const auto& f : fs) {
      V3 n = cross(m.pos[f.b] - m.pos[f.a], m.pos[f.c] - m.pos[f.a]);
      m.normal[f.a] = m.normal[f.a] + n;
      m.normal[f.b] = m.normal[f.b] + n;
      m.normal[f.c] = m.normal[f.c] + n;
    }
  }
  for (auto& n : m.normal) n = normalized(n);
}

// Joins the parts into one closed genus-0 surface: for each pair of overlapping parts, remove a
// face of A that lies inside B and a face of B inside A and connect the two triangular holes with a
// 6-triangle tube (a connected sum). Both faces lie in the overlap, so the tube is hidden inside the
// body. Each join removes 2 faces and adds 6: F = Σ 2(V_i − 2) + 4·(P − 1) = 2V − 4 = 13776.
void join_parts(Mesh& m) {
  const std::vector<std::pair<std::string, std::string>> joins = {
      {"torso", "head"},         {"torso", "left_leg"},        {"torso", "right_leg"},
      {"torso", "left_arm"},     {"torso", "right_arm"},       {"left_leg", "left_foot"},
      {"right_leg", "right_foot"}};
  std::vector<std::vector<char>> removed;
  for (const auto& f : m.part_faces) removed.emplace_back(f.size(), 0);
  auto centroid = [&](const Face& f) { return (1.0 / 3.0) * (m.pos[f.a] + m.pos[f.b] + m.pos[f.c]); };
  auto candidates = [&](int a, int b, double thr) {
    std::vector<size_t> out;
    const auto& pr = m.profiles[b];
    for (size_t i = 0; i < m.part_faces[a].size(); ++i) {
      const Face& f = m.part_faces[a][i];
      if (removed[a][i]) continue;
      // Stay off the poles: their fans are where a removed face would leave a visible notch.
      if (m.info[f.a].ring < 0 || m.info[f.b].ring < 0 || m.info[f.c].ring < 0) continue;
      if (m.info[f.a].ring >= m.defs[a].R || m.info[f.b].ring >= m.defs[a].R || m.info[f.c].ring >= m.defs[a].R)
        continue;
      if (pr.inside_measure(m.pos[f.a]) < thr && pr.inside_measure(m.pos[f.b]) < thr &&
          pr.inside_measure(m.pos[f.c]) < thr)
        out.push_back(i);
    }
    return out;
  };
  for (const auto& [na, nb] : joins) {
    int a = m.part_of(na), b = m.part_of(nb);
    std::vector<size_t> ca, cb;
    for (double thr : {0.6, 0.8, 0.95}) {
      ca = candidates(a, b, thr);
      cb = candidates(b, a, thr);
      if (!ca.empty() && !cb.empty()) break;
    }
    if (ca.empty() || cb.empty()) throw std::logic_error("synthetic model: parts " + na + ", " + nb + " do not overlap");
    size_t ia = ca[0], ib = cb[0];
    double best = std::numeric_limits<double>::infinity();
    for (size_t i : ca) {
      V3 pa = centroid(m.part_faces[a][i]);
      for (size_t j : cb) {
        double dd = norm(pa - centroid(m.part_faces[b][j]));
        if (dd < best) best = dd, ia = i, ib = j;
      }
    }
    removed[a][ia] = removed[b][ib] = 1;
    const Face fa = m.part_faces[a][ia], fb = m.part_faces[b][ib];
    const std::array<int64_t, 3> A = {fa.a, fa.b, fa.c}, B = {fb.a, fb.b, fb.c};
    // Hole A's boundary is walked a0→a1→a2 by the tube, hole B's the same way round its own
    // face; pairing a_i with b_{r−i} runs the two loops in opposite directions, as a tube needs.
    // The rotation r with the shortest rungs avoids a twisted tube.
    int best_r = 0;
    double best_len = std::numeric_limits<double>::infinity();
    for (int r = 0; r < 3; ++r) {
      double l = 0;
      for (int i = 0; i < 3; ++i) l += norm(m.pos[A[i]] - m.pos[B[((r - i) % 3 + 3) % 3]]);
      if (l < best_len) best_len = l, best_r = r;
    }
    auto mb = [&](int i) { return B[(((best_r - i) % 3) + 3) % 3]; };
    for (int i = 0; i < 3; ++i) {
      int i1 = (i + 1) % 3;
      m.connectors.push_back({A[i], A[i1], mb(i1)});
      m.connectors.push_back({A[i], mb(i1), mb(i)});
    }
  }
  for (size_t p = 0; p < m.part_faces.size(); ++p) {
    std::vector<Face> kept;
    for (size_t i = 0; i < m.part_faces[p].size(); ++i) {
      if (!removed[p][i]) kept.push_back(m.part_faces[p][i]);
    }
    m.part_faces[p] = std::move(kept);
  }
  int64_t ff = 0;
  for (size_t p = 0; p < m.defs.size(); ++p) {
    const auto& d = m.defs[p];
    m.layout.push_back({d.name, m.first_vertex[p], static_cast<int64_t>(d.R) * d.S + 2, ff,
                        static_cast<int64_t>(m.part_faces[p].size())});
    ff += static_cast<int64_t>(m.part_faces[p].size());
  }
  if (ff + static_cast<int64_t>(m.connectors.size()) != kNumFaces)
    throw std::logic_error("synthetic model: face count is not 13776");
}

const Mesh& mesh() {
  // The geometry does not depend on the options (they only scale it and add random shape
  // directions), so it is built once; a function-local static is thread-safe to initialise.
  static const Mesh m = [] {
    Mesh out;
    build_parts(out);
    join_parts(out);
    return out;
  }();
  return m;
}

// --- Skinning weights ----------------------------------------------------------------------------

using Weights = std::array<double, kJ>;

// Along each part, vertices belong to the joint whose rotation moves that bone (SMPL's
// convention: a bone's vertices follow its proximal joint) and blend smoothly to the next joint
// over a window around that joint's centre.
Weights chain_weights(const Mesh& m, int p, double t) {
  const auto& d = m.defs[p];
  Weights w{};
  std::vector<double> brk;
  for (size_t i = 1; i < d.chain.size(); ++i) {
    for (const auto& k : d.keys) {
      if (k.joint == d.chain[i]) brk.push_back(dot(m.profiles[p].e, k.c));
    }
  }
  for (size_t i = 0; i < brk.size(); ++i) {
    if (std::abs(t - brk[i]) < d.widths[i]) {
      double u = smoothstep01((t - (brk[i] - d.widths[i])) / (2 * d.widths[i]));
      w[d.chain[i]] = 1 - u;
      w[d.chain[i + 1]] = u;
      return w;
    }
  }
  size_t seg = 0;
  while (seg < brk.size() && t >= brk[seg]) ++seg;
  w[d.chain[seg]] = 1.0;
  return w;
}

Weights vertex_weights(const Mesh& m, int64_t v) {
  const auto& in = m.info[v];
  const auto& d = m.defs[in.part];
  Weights w = chain_weights(m, in.part, in.s);
  if (d.kind == Kind::Torso) {
    const V3 p = m.pos[v];
    const bool left = p.x > 0;
    auto overlay = [&](double f, int j) {
      if (f <= 0) return;
      for (auto& x : w) x *= (1 - f);
      w[j] += f;
    };
    // Upper lateral torso (around the armpits and the top of the shoulders) follows the collars,
    // the sides of the buttocks follow the hips, as in SMPL's weights.
    overlay(ramp(0.07, 0.15, std::abs(p.x)) * ramp(0.10, 0.20, p.y), left ? 13 : 14);
    overlay(ramp(0.02, 0.10, std::abs(p.x)) * ramp(-0.20, -0.30, p.y), left ? 1 : 2);
  }
  // At most 4 influences, as SMPL (the chains give ≤ 3; this guards later edits).
  std::array<int, kJ> idx;
  for (int j = 0; j < kJ; ++j) idx[j] = j;
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return w[a] > w[b]; });
  double sum = 0;
  for (int r = 0; r < kJ; ++r) {
    if (r >= 4 || w[idx[r]] < 1e-12) w[idx[r]] = 0;
    sum += w[idx[r]];
  }
  for (auto& x : w) x /= sum;
  return w;
}

// --- Shape directions ------------------------------------------------------------------------------

struct Rng {  // splitmix64: tiny, portable, the same stream on every platform
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
  V3 unit() {
    // Uniform on the sphere: z uniform in [−1, 1], azimuth uniform.
    double z = 2 * uniform() - 1, a = 2 * kPi * uniform(), r = std::sqrt(std::max(0.0, 1 - z * z));
    return {r * std::cos(a), r * std::sin(a), z};
  }
};

// Designed directions 0..9 (metres per unit beta, before the height scale).
V3 designed_direction(const Mesh& m, int64_t v, int k) {
  const auto& in = m.info[v];
  const auto& d = m.defs[in.part];
  const V3 p = m.pos[v];
  const V3 rad = p - in.centre;  // radial offset in the cross-section: scaling it keeps centroids
  const double side = d.side;
  auto along = [&](int j0, int j1) {  // 0 at joint j0's ring, 1 at j1's, along this part
    double t0 = 0, t1 = 1;
    for (const auto& key : d.keys) {
      if (key.joint == j0) t0 = dot(m.profiles[in.part].e, key.c);
      if (key.joint == j1) t1 = dot(m.profiles[in.part].e, key.c);
    }
    return soft_clamp01((in.s - t0) / (t1 - t0), 0.05);
  };
  const bool limb = d.kind == Kind::Leg || d.kind == Kind::Arm;
  switch (k) {
    case 0:  // stature: +8 cm per unit, mostly in y, about the pelvis; a little overall size
      return {0.015 * p.x, 0.047 * (p.y + 0.22), 0.015 * p.z};
    case 1: {  // weight / girth: every cross-section grows, the torso most
      double g = d.kind == Kind::Torso ? 0.12 : limb ? 0.08 : d.kind == Kind::Head ? 0.02 : 0.03;
      return g * rad;
    }
    case 2:  // shoulder width
      if (d.kind == Kind::Arm) return {side * 0.02, 0, 0};
      if (d.kind == Kind::Torso) return {0.02 * (p.x / 0.17) * ramp(0.0, 0.22, p.y), 0, 0};
      return {};
    case 3:  // leg length: the shin and thigh stretch down, the foot follows
      if (d.kind == Kind::Leg) return {0, -0.05 * along(side > 0 ? 1 : 2, side > 0 ? 7 : 8), 0};
      if (d.kind == Kind::Foot) return {0, -0.05, 0};
      return {};
    case 4:  // belly: the front of the waist pushes out
      if (d.kind == Kind::Torso) {
        double front = std::max(0.0, rad.z) / 0.1;
        return (0.03 * std::exp(-std::pow((p.y + 0.05) / 0.12, 2)) * front * front) * normalized(rad);
      }
      return {};
    case 5:  // arm length: upper arm and forearm stretch, the hand follows
      if (d.kind == Kind::Arm) return {side * 0.05 * along(side > 0 ? 16 : 17, side > 0 ? 20 : 21), 0, 0};
      return {};
    case 6:  // hip width
      if (d.kind == Kind::Leg || d.kind == Kind::Foot) return {side * 0.012, 0, 0};
      if (d.kind == Kind::Torso) return {0.012 * (p.x / 0.165) * ramp(-0.05, -0.25, p.y), 0, 0};
      return {};
    case 7:  // head size, about the centre of the skull; the neck stays
      if (d.kind == Kind::Head) return (0.06 * ramp(0.30, 0.38, p.y)) * (p - V3{0, 0.44, 0.01});
      return {};
    case 8: {  // torso length: the trunk stretches up from the pelvis, head and arms ride on it
      auto T = [](double y) { return 0.03 * soft_clamp01((y + 0.22) / 0.51, 0.05); };
      if (d.kind == Kind::Torso || d.kind == Kind::Head) return {0, T(p.y), 0};
      if (d.kind == Kind::Arm) return {0, T(0.225), 0};
      return {};
    }
    case 9:  // limb muscle: arms and legs thicken
      return limb ? 0.10 * rad : V3{};
    default:
      return {};
  }
}

// --- Regressor helpers ---------------------------------------------------------------------------

using Row = std::vector<std::pair<int64_t, double>>;

Row ring_row(const Mesh& m, int part, int ring) {
  Row r;
  const int S = m.defs[part].S;
  for (int j = 0; j < S; ++j) r.push_back({m.vid(part, ring, j), 1.0 / S});
  return r;
}

// A 2 × 2 vertex patch on the surface of `part` centred near ring position t and ring angle th
// (in the head's frame a1 = +x, a2 = −z: th = 0 is the subject's left, 3π/2 the front).
Row patch_row(const Mesh& m, int part, double t, double th) {
  const auto& d = m.defs[part];
  int best = 0;
  for (int r = 0; r + 1 < d.R; ++r) {
    if (std::abs(0.5 * (m.ring_s[part][r] + m.ring_s[part][r + 1]) - t) <
        std::abs(0.5 * (m.ring_s[part][best] + m.ring_s[part][best + 1]) - t))
      best = r;
  }
  int j0 = static_cast<int>(std::lround(th * d.S / (2 * kPi) - 0.5));
  Row row;
  for (int dr = 0; dr < 2; ++dr) {
    for (int dj = 0; dj < 2; ++dj) row.push_back({m.vid(part, best + dr, j0 + dj), 0.25});
  }
  return row;
}

double scale_for(const Mesh& m, double height_m) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : m.pos) lo = std::min(lo, p.y), hi = std::max(hi, p.y);
  return height_m / (hi - lo);
}

void check_options(const SyntheticModelOptions& o) {
  SMPLCAP_CHECK(o.num_betas() >= 0 && o.num_betas() <= kMaxBetas, ConfigError,
                "SyntheticModelOptions.num_betas must be in [0, ", kMaxBetas, "], got ", o.num_betas());
  SMPLCAP_CHECK(std::isfinite(o.height_m()) && o.height_m() > 0, ConfigError,
                "SyntheticModelOptions.height_m must be a positive number of metres, got ", o.height_m());
}

at::Tensor dense_rows(const std::vector<Row>& rows, int64_t n) {
  auto t = torch::zeros({static_cast<int64_t>(rows.size()), n}, torch::kFloat64);
  double* p = t.data_ptr<double>();
  for (size_t r = 0; r < rows.size(); ++r) {
    for (const auto& [v, w] : rows[r]) p[r * n + v] += w;
  }
  return t;
}

}  // namespace

std::vector<std::string> write_synthetic_model(const std::string& out, const SyntheticModelOptions& opts) {
  const ModelData model = make_synthetic_model(opts);
  const std::string ext = file_extension(out);
  std::vector<std::string> paths;
  if (ext == ".h5" || ext == ".hdf5" || ext == ".npz" || ext == ".pkl") {
    paths.push_back(out);
  } else {
    for (const char* e : {".h5", ".npz", ".pkl"}) paths.push_back((std::filesystem::path(out) / (std::string("synthetic_smpl") + e)).string());
  }
  for (const auto& p : paths) {
    save_model_data(model, p);
    log_info("wrote ", p, " (", model.num_vertices(), " vertices, ", model.faces.size(0), " faces, ", model.num_betas(),
             " shape directions)");
  }
  return paths;
}

bool is_synthetic_data(const std::string& path) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::absolute(path, ec);
  if (ec) return false;
  if (!std::filesystem::is_directory(p, ec)) p = p.parent_path();
  for (int up = 0; up < 4 && !p.empty(); ++up, p = p.parent_path()) {
    if (std::filesystem::exists(p / kSyntheticDataMarker, ec)) return true;
    if (p == p.root_path()) break;
  }
  return false;
}

bool is_synthetic_model_name(const std::string& name) { return name == "synthetic" || name == "<synthetic>"; }

SMPL load_body_model(const std::string& path_or_synthetic, int64_t num_betas, c10::ScalarType dtype, c10::Device device) {
  if (is_synthetic_model_name(path_or_synthetic)) return SMPL(make_synthetic_model(), num_betas, dtype, device);
  return SMPL(path_or_synthetic, num_betas, dtype, device);
}

ModelData make_synthetic_model(const SyntheticModelOptions& opts) {
  check_options(opts);
  const Mesh& m = mesh();
  const int64_t N = kNumVertices;
  const int64_t S = opts.num_betas();
  const double k = scale_for(m, opts.height_m());
  ModelData out;
  out.source = "<synthetic>";

  out.v_template = torch::empty({N, 3}, torch::kFloat64);
  {
    double* p = out.v_template.data_ptr<double>();
    for (int64_t v = 0; v < N; ++v) {
      p[3 * v] = k * m.pos[v].x, p[3 * v + 1] = k * m.pos[v].y, p[3 * v + 2] = k * m.pos[v].z;
    }
  }

  out.faces = torch::empty({kNumFaces, 3}, torch::kInt64);
  {
    int64_t* f = out.faces.data_ptr<int64_t>();
    auto put = [&](const Face& x) { f[0] = x.a, f[1] = x.b, f[2] = x.c, f += 3; };
    for (const auto& fs : m.part_faces) {
      for (const auto& x : fs) put(x);
    }
    for (const auto& x : m.connectors) put(x);
  }

  out.kintree_table = torch::empty({2, kJ}, torch::kInt64);
  {
    auto kt = out.kintree_table.accessor<int64_t, 2>();
    for (int j = 0; j < kJ; ++j) kt[0][j] = parent_of(j), kt[1][j] = j;
  }

  std::vector<Weights> W(N);
  out.weights = torch::empty({N, kJ}, torch::kFloat64);
  {
    double* p = out.weights.data_ptr<double>();
    for (int64_t v = 0; v < N; ++v) {
      W[v] = vertex_weights(m, v);
      std::memcpy(p + v * kJ, W[v].data(), sizeof(double) * kJ);
    }
  }

  // Shape directions: 0..9 designed, 10.. smooth random fields (a few long-wavelength plane waves
  // in world space, so overlapping parts move together and stay closed), decaying like PCA variances.
  out.shapedirs = torch::zeros({N, 3, S}, torch::kFloat64);
  {
    double* p = out.shapedirs.data_ptr<double>();
    for (int64_t b = 0; b < std::min<int64_t>(S, 10); ++b) {
      for (int64_t v = 0; v < N; ++v) {
        V3 dv = designed_direction(m, v, static_cast<int>(b));
        for (int d = 0; d < 3; ++d) p[(v * 3 + d) * S + b] = k * comp(dv, d);
      }
    }
    constexpr int kWaves = 4;
    for (int64_t b = 10; b < S; ++b) {
      Rng rng{opts.seed() * 0x100000001B3ull + static_cast<uint64_t>(b) * 0x9E3779B97F4A7C15ull};
      const double amp = 0.008 / std::sqrt(1.0 + 0.1 * (b - 10)) / std::sqrt(static_cast<double>(kWaves));
      std::array<V3, kWaves> dir, omega;
      std::array<double, kWaves> phase;
      for (int w = 0; w < kWaves; ++w) {
        dir[w] = rng.unit();
        double wavelength = 0.5 + rng.uniform();  // 0.5 .. 1.5 m: low frequency on a 1.7 m body
        omega[w] = (2 * kPi / wavelength) * rng.unit();
        phase[w] = 2 * kPi * rng.uniform();
      }
      for (int64_t v = 0; v < N; ++v) {
        V3 dv{};
        for (int w = 0; w < kWaves; ++w) dv = dv + (amp * std::sin(dot(omega[w], m.pos[v]) + phase[w])) * dir[w];
        for (int d = 0; d < 3; ++d) p[(v * 3 + d) * S + b] = k * comp(dv, d);
      }
    }
  }

  // Pose blend shapes (feature (R_j − I) of joints 1..23, entry 9(j−1) + 3r + c): around each
  // joint, where its weight blends with its parent's, the skin bulges along the vertex normal by
  //   A·(3 − tr R)  (a bend in any direction fattens the joint)  +
  //   B·nᵀ(R − I)t  (the side the bone t swings towards is compressed and bulges).
  // Both terms are linear in R − I, as SMPL's pose blend shapes are, and millimetre sized.
  out.posedirs = torch::zeros({N, 3, kPoseDim}, torch::kFloat64);
  const at::Tensor J = synthetic_rest_joints(opts);  // only bone directions are used
  {
    auto Ja = J.accessor<double, 2>();
    auto joint = [&](int j) { return V3{Ja[j][0], Ja[j][1], Ja[j][2]}; };
    std::array<V3, kJ> bone{};
    for (int j = 1; j < kJ; ++j) {
      int child = -1;
      for (int c = j + 1; c < kJ && child < 0; ++c) {
        if (parent_of(c) == j) child = c;
      }
      bone[j] = child >= 0 ? normalized(joint(child) - joint(j)) : normalized(joint(j) - joint(parent_of(j)));
    }
    constexpr double A = 0.004, B = 0.006;
    double* p = out.posedirs.data_ptr<double>();
    for (int64_t v = 0; v < N; ++v) {
      const V3 n = m.normal[v];
      for (int j = 1; j < kJ; ++j) {
        const double mask = 4.0 * W[v][j] * W[v][parent_of(j)];
        if (mask <= 0) continue;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) {
            const double coef = mask * ((r == c ? -A : 0.0) + B * comp(n, r) * comp(bone[j], c));
            for (int d = 0; d < 3; ++d) p[(v * 3 + d) * kPoseDim + 9 * (j - 1) + 3 * r + c] = k * coef * comp(n, d);
          }
        }
      }
    }
  }

  // Joint regressor: each joint is the centroid of the one ring placed at its centre (tens of
  // vertices, like SMPL's sparse rows); the ring moves with the surface under shape changes.
  std::vector<Row> jrows(kJ);
  for (int p = 0; p < static_cast<int>(m.defs.size()); ++p) {
    for (const auto& key : m.defs[p].keys) {
      if (key.joint >= 0) jrows[key.joint] = ring_row(m, p, m.ring_of_joint(p, key.joint));
    }
  }
  out.J_regressor = dense_rows(jrows, N);

  // cocoplus (LSP-14 + 5 face points), HMR's order.
  {
    const int head = m.part_of("head");
    const int ll = m.part_of("left_leg"), rl = m.part_of("right_leg");
    const int la = m.part_of("left_arm"), ra = m.part_of("right_arm");
    auto jr = [&](int part, int joint) { return ring_row(m, part, m.ring_of_joint(part, joint)); };
    auto near = [&](int part, double t) { return ring_row(m, part, m.nearest_ring(part, t)); };
    const double hip_s = 0.31 + 0.03;  // LSP hips sit a little below SMPL's hip joints
    Row top;  // crown: the top pole and the ring next to it
    top.push_back({m.vid(head, m.defs[head].R, 0), 0.5});
    for (const auto& [v, w] : ring_row(m, head, m.defs[head].R - 1)) top.push_back({v, 0.5 * w});
    const double eye = 20.0 * kPi / 180.0;  // eyes 20° either side of the front
    std::vector<Row> c = {
        jr(rl, 8),                                   // 0 R ankle
        jr(rl, 5),                                   // 1 R knee
        near(rl, hip_s),                             // 2 R hip
        near(ll, hip_s),                             // 3 L hip
        jr(ll, 4),                                   // 4 L knee
        jr(ll, 7),                                   // 5 L ankle
        jr(ra, 21),                                  // 6 R wrist
        jr(ra, 19),                                  // 7 R elbow
        jr(ra, 17),                                  // 8 R shoulder
        jr(la, 16),                                  // 9 L shoulder
        jr(la, 18),                                  // 10 L elbow
        jr(la, 20),                                  // 11 L wrist
        near(head, 0.30),                            // 12 neck
        top,                                         // 13 head top
        patch_row(m, head, 0.425, 1.5 * kPi),        // 14 nose (front = −a2 = +z)
        patch_row(m, head, 0.465, 1.5 * kPi + eye),  // 15 L eye (+x)
        patch_row(m, head, 0.465, 1.5 * kPi - eye),  // 16 R eye
        patch_row(m, head, 0.44, 0.0),               // 17 L ear
        patch_row(m, head, 0.44, kPi),               // 18 R ear
    };
    out.cocoplus_regressor = dense_rows(c, N);
  }
  return out;
}

at::Tensor synthetic_rest_joints(const SyntheticModelOptions& opts) {
  check_options(opts);
  const Mesh& m = mesh();
  const double k = scale_for(m, opts.height_m());
  auto J = torch::zeros({kJ, 3}, torch::kFloat64);
  auto a = J.accessor<double, 2>();
  for (const auto& d : m.defs) {
    for (const auto& key : d.keys) {
      if (key.joint < 0) continue;
      a[key.joint][0] = k * key.c.x, a[key.joint][1] = k * key.c.y, a[key.joint][2] = k * key.c.z;
    }
  }
  return J;
}

std::vector<SyntheticPart> synthetic_model_parts() { return mesh().layout; }

std::string describe_synthetic_model(const SyntheticModelOptions& opts) {
  check_options(opts);
  const Mesh& m = mesh();
  std::ostringstream os;
  os << "synthetic SMPL-format body model (not SMPL; no SMPL data): " << kNumVertices << " vertices, "
     << kNumFaces << " faces (one closed genus-0 surface), " << kJ << " joints (SMPL tree), "
     << opts.num_betas() << " shape directions, " << kPoseDim << " pose directions, stature " << opts.height_m()
     << " m\n";
  os << "parts:";
  for (const auto& p : m.layout) os << " " << p.name << " (" << p.num_vertices << " v)";
  os << "\nbetas: 0 stature (+8 cm/unit), 1 girth, 2 shoulder width, 3 leg length, 4 belly, 5 arm length, "
        "6 hip width, 7 head size, 8 torso length, 9 limb muscle, 10.. smooth random fields (seed "
     << opts.seed() << ")\n";
  return os.str();
}

}  // namespace smplcap::body
