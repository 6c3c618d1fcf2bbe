// SPDX-License-Identifier: BSD-3-Clause
// The synthetic SMPL-format model must look like SMPL to every consumer: SMPL's sizes and tree, a
// closed outward-oriented mesh, valid weights/regressors and blend shapes that behave as documented.
#include "smplcap/body/synthetic.h"

#include <gtest/gtest.h>
#include <torch/types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "smplcap/core/error.h"

namespace smplcap::body {
namespace {

// Built once: the tests only read it.
const ModelData& model() {
  static const ModelData m = make_synthetic_model();
  return m;
}

double height_of(const at::Tensor& v) {
  auto y = v.select(1, 1);
  return (y.max() - y.min()).item<double>();
}

std::vector<std::array<int64_t, 3>> faces_of(const ModelData& m) {
  auto f = m.faces.contiguous();
  std::vector<std::array<int64_t, 3>> out(f.size(0));
  std::memcpy(out.data(), f.data_ptr<int64_t>(), sizeof(int64_t) * f.numel());
  return out;
}

double signed_volume(const at::Tensor& verts, const std::vector<std::array<int64_t, 3>>& faces, int64_t first,
                     int64_t count) {
  auto v = verts.accessor<double, 2>();
  double s = 0;
  for (int64_t i = first; i < first + count; ++i) {
    const auto& f = faces[i];
    double a[3], b[3], c[3];
    for (int d = 0; d < 3; ++d) a[d] = v[f[0]][d], b[d] = v[f[1]][d], c[d] = v[f[2]][d];
    s += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
          a[2] * (b[0] * c[1] - b[1] * c[0])) /
         6.0;
  }
  return s;
}

double x(const at::Tensor& J, int64_t i) { return J[i][0].item<double>(); }
double y(const at::Tensor& J, int64_t i) { return J[i][1].item<double>(); }
double z(const at::Tensor& J, int64_t i) { return J[i][2].item<double>(); }

TEST(SyntheticModel, HasSmplSizesAndTypes) {
  const auto& m = model();
  EXPECT_EQ(m.v_template.sizes(), (std::vector<int64_t>{6890, 3}));
  EXPECT_EQ(m.shapedirs.sizes(), (std::vector<int64_t>{6890, 3, 10}));
  EXPECT_EQ(m.posedirs.sizes(), (std::vector<int64_t>{6890, 3, 207}));
  EXPECT_EQ(m.J_regressor.sizes(), (std::vector<int64_t>{24, 6890}));
  EXPECT_EQ(m.weights.sizes(), (std::vector<int64_t>{6890, 24}));
  EXPECT_EQ(m.kintree_table.sizes(), (std::vector<int64_t>{2, 24}));
  EXPECT_EQ(m.faces.sizes(), (std::vector<int64_t>{13776, 3}));
  ASSERT_TRUE(m.has_cocoplus_regressor());
  EXPECT_EQ(m.cocoplus_regressor.sizes(), (std::vector<int64_t>{19, 6890}));
  for (const auto* t : {&m.v_template, &m.shapedirs, &m.posedirs, &m.J_regressor, &m.weights,
                        &m.cocoplus_regressor}) {
    EXPECT_EQ(t->scalar_type(), at::kDouble);
    EXPECT_TRUE(t->device().is_cpu());
    EXPECT_TRUE(torch::isfinite(*t).all().item<bool>());
  }
  EXPECT_EQ(m.faces.scalar_type(), at::kLong);
  EXPECT_EQ(m.kintree_table.scalar_type(), at::kLong);
  EXPECT_EQ(m.num_vertices(), 6890);
  EXPECT_EQ(m.num_joints(), 24);
  EXPECT_EQ(m.num_betas(), 10);
  EXPECT_NO_THROW(m.validate());
}

TEST(SyntheticModel, UsesSmplKinematicTree) {
  const std::vector<int64_t> expected = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8,
                                         9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
  EXPECT_EQ(model().parents(), expected);
  auto kt = model().kintree_table;
  EXPECT_EQ(kt[0][0].item<int64_t>(), -1);
  EXPECT_TRUE(torch::equal(kt[1], torch::arange(24, torch::kLong)));
}

TEST(SyntheticModel, SkinningWeightsAreConvexWithAtMostFourInfluences) {
  const auto& w = model().weights;
  EXPECT_GE(w.min().item<double>(), 0.0);
  EXPECT_LE((w > 0).sum(1).max().item<int64_t>(), 4);
  EXPECT_LT((w.sum(1) - 1).abs().max().item<double>(), 1e-12);
  // Blending exists (smooth joints), and every joint drives some vertices.
  EXPECT_GE((w > 0).sum(1).max().item<int64_t>(), 2);
  EXPECT_TRUE(((w > 0.5).sum(0) > 0).all().item<bool>());
}

TEST(SyntheticModel, RegressorsAreSparseConvexRows) {
  for (const auto* r : {&model().J_regressor, &model().cocoplus_regressor}) {
    EXPECT_GE(r->min().item<double>(), 0.0);
    EXPECT_LT((r->sum(1) - 1).abs().max().item<double>(), 1e-12);
    auto nnz = (*r > 0).sum(1);
    EXPECT_GE(nnz.min().item<int64_t>(), 4);
    EXPECT_LE(nnz.max().item<int64_t>(), 100);
  }
  auto nnz = (model().J_regressor > 0).sum(1);
  EXPECT_GE(nnz.min().item<int64_t>(), 10);  // tens of vertices per joint, as SMPL's
}

TEST(SyntheticModel, RestPoseHasHumanStature) {
  const auto& v = model().v_template;
  const double h = height_of(v);
  EXPECT_GE(h, 1.6);
  EXPECT_LE(h, 1.8);
  EXPECT_NEAR(h, 1.70, 1e-9);
  auto yv = v.select(1, 1);
  EXPECT_NEAR(yv.min().item<double>(), -1.15, 0.05);  // soles
  EXPECT_NEAR(yv.max().item<double>(), 0.55, 0.05);   // crown
  // T-pose: the arms span about the stature.
  auto xv = v.select(1, 0);
  EXPECT_NEAR((xv.max() - xv.min()).item<double>(), 1.70, 0.12);
  EXPECT_NEAR(xv.max().item<double>(), -xv.min().item<double>(), 1e-9);

  SyntheticModelOptions tall;
  tall.height_m(1.85);
  EXPECT_NEAR(height_of(make_synthetic_model(tall).v_template), 1.85, 1e-9);
}

TEST(SyntheticModel, JointRegressorReproducesDesignedJoints) {
  const auto& m = model();
  auto J = torch::matmul(m.J_regressor, m.v_template);
  auto designed = synthetic_rest_joints();
  ASSERT_EQ(designed.sizes(), (std::vector<int64_t>{24, 3}));
  EXPECT_LT((J - designed).abs().max().item<double>(), 1e-9);
  // Pelvis near SMPL's rest pelvis, the rest of the tree in human order.
  EXPECT_NEAR(x(J, 0), 0.0, 1e-9);
  EXPECT_NEAR(y(J, 0), -0.22, 0.03);
  EXPECT_NEAR(z(J, 0), 0.0, 0.05);
  EXPECT_GT(x(J, 1), 0.03);   // left hip on +x
  EXPECT_LT(x(J, 2), -0.03);  // right hip on −x
  for (int side = 0; side < 2; ++side) {
    const int hip = 1 + side, knee = 4 + side, ankle = 7 + side, foot = 10 + side;
    EXPECT_LT(y(J, hip), y(J, 0));
    EXPECT_LT(y(J, knee), y(J, hip) - 0.3);
    EXPECT_LT(y(J, ankle), y(J, knee) - 0.3);
    EXPECT_GT(z(J, foot), z(J, ankle) + 0.05);  // toes forward (+z)
    const double s = side == 0 ? 1.0 : -1.0;
    const int collar = 13 + side, shoulder = 16 + side, elbow = 18 + side, wrist = 20 + side, hand = 22 + side;
    EXPECT_GT(s * x(J, collar), 0.0);
    EXPECT_GT(s * x(J, shoulder), s * x(J, collar) + 0.05);
    EXPECT_GT(s * x(J, elbow), s * x(J, shoulder) + 0.2);  // arms horizontal along ±x
    EXPECT_GT(s * x(J, wrist), s * x(J, elbow) + 0.2);
    EXPECT_GT(s * x(J, hand), s * x(J, wrist));
    EXPECT_NEAR(y(J, wrist), y(J, shoulder), 0.03);
  }
  EXPECT_LT(y(J, 0), y(J, 3));
  EXPECT_LT(y(J, 3), y(J, 6));
  EXPECT_LT(y(J, 6), y(J, 9));
  EXPECT_LT(y(J, 9), y(J, 12));
  EXPECT_LT(y(J, 12), y(J, 15));  // head above neck
  // Left/right joints mirror each other.
  const std::vector<int> flip = {0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};
  auto mirrored = J.index_select(0, torch::tensor(std::vector<int64_t>(flip.begin(), flip.end())));
  mirrored.select(1, 0).neg_();
  EXPECT_LT((mirrored - J).abs().max().item<double>(), 1e-12);
}

TEST(SyntheticModel, CocoplusRegressorPointsAreWhereLspPutsThem) {
  const auto& m = model();
  auto K = torch::matmul(m.cocoplus_regressor, m.v_template);
  auto J = torch::matmul(m.J_regressor, m.v_template);
  // Subject's right is −x.
  for (int i : {0, 1, 2, 6, 7, 8}) EXPECT_LT(x(K, i), -0.03) << i;
  for (int i : {3, 4, 5, 9, 10, 11}) EXPECT_GT(x(K, i), 0.03) << i;
  EXPECT_NEAR(y(K, 0), y(J, 8), 0.03);   // R ankle
  EXPECT_NEAR(y(K, 1), y(J, 5), 0.03);   // R knee
  EXPECT_NEAR(x(K, 6), x(J, 21), 0.03);  // R wrist
  EXPECT_NEAR(x(K, 10), x(J, 18), 0.03); // L elbow
  EXPECT_GT(y(K, 12), y(J, 9));          // neck above the chest
  // Head top is the top of the body; the face is at the front.
  EXPECT_NEAR(y(K, 13), m.v_template.select(1, 1).max().item<double>(), 0.01);
  for (int i = 0; i < 19; ++i) {
    if (i != 13) {
      EXPECT_LT(y(K, i), y(K, 13)) << i;
    }
  }
  EXPECT_NEAR(x(K, 14), 0.0, 1e-9);
  EXPECT_GT(z(K, 14), z(J, 15) + 0.07);  // nose well in front of the head joint
  EXPECT_GT(z(K, 14), z(K, 15));         // nose in front of the eyes
  EXPECT_GT(x(K, 15), 0.01);             // L eye
  EXPECT_LT(x(K, 16), -0.01);            // R eye
  EXPECT_GT(x(K, 17), x(K, 15) + 0.03);  // L ear beside the left eye
  EXPECT_LT(x(K, 18), x(K, 16) - 0.03);
  EXPECT_GT(y(K, 15), y(K, 14));  // eyes above the nose
}

TEST(SyntheticModel, MeshIsOneClosedOutwardGenusZeroSurface) {
  const auto& m = model();
  auto faces = faces_of(m);
  const int64_t N = m.num_vertices();
  std::map<std::pair<int64_t, int64_t>, int> directed;
  for (const auto& f : faces) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(f[k], 0);
      ASSERT_LT(f[k], N);
      ASSERT_NE(f[k], f[(k + 1) % 3]);
      directed[{f[k], f[(k + 1) % 3]}]++;
    }
  }
  // Consistently oriented 2-manifold: every directed edge once, and its reverse once.
  for (const auto& [e, count] : directed) {
    ASSERT_EQ(count, 1);
    auto rev = directed.find({e.second, e.first});
    ASSERT_NE(rev, directed.end());
  }
  const int64_t E = static_cast<int64_t>(directed.size()) / 2;
  EXPECT_EQ(N - E + static_cast<int64_t>(faces.size()), 2);  // Euler characteristic of a sphere
  // One connected component (union-find over edges), every vertex used.
  std::vector<int64_t> parent(N);
  for (int64_t i = 0; i < N; ++i) parent[i] = i;
  std::function<int64_t(int64_t)> find = [&](int64_t a) { return parent[a] == a ? a : parent[a] = find(parent[a]); };
  for (const auto& [e, c] : directed) parent[find(e.first)] = find(e.second);
  std::set<int64_t> roots;
  for (int64_t i = 0; i < N; ++i) roots.insert(find(i));
  EXPECT_EQ(roots.size(), 1u);
  std::vector<char> used(N, 0);
  for (const auto& f : faces) used[f[0]] = used[f[1]] = used[f[2]] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), N);
  // Outward normals: the enclosed volume is positive, part by part and in total.
  const double total = signed_volume(m.v_template, faces, 0, static_cast<int64_t>(faces.size()));
  EXPECT_GT(total, 0.04);  // m³: a 1.7 m adult is ≈ 0.065 m³
  EXPECT_LT(total, 0.12);
  for (const auto& p : synthetic_model_parts()) {
    EXPECT_GT(signed_volume(m.v_template, faces, p.first_face, p.num_faces), 1e-4) << p.name;
  }
}

TEST(SyntheticModel, PartLayoutCoversTheMesh) {
  auto parts = synthetic_model_parts();
  ASSERT_EQ(parts.size(), 8u);
  EXPECT_EQ(parts[0].name, "torso");
  int64_t v = 0, f = 0;
  for (const auto& p : parts) {
    EXPECT_EQ(p.first_vertex, v);
    EXPECT_EQ(p.first_face, f);
    v += p.num_vertices;
    f += p.num_faces;
  }
  EXPECT_EQ(v, 6890);
  EXPECT_EQ(f + 6 * 7, 13776);  // 7 connector tubes of 6 triangles close the rest
}

TEST(SyntheticModel, BetaZeroControlsStature) {
  const auto& m = model();
  const double h0 = height_of(m.v_template);
  const double up = height_of(m.v_template + m.shapedirs.select(2, 0));
  const double down = height_of(m.v_template - m.shapedirs.select(2, 0));
  EXPECT_GT(up - h0, 0.05);
  EXPECT_LT(up - h0, 0.12);
  EXPECT_GT(h0 - down, 0.05);
  EXPECT_LT(h0 - down, 0.12);
  // The other designed directions are bounded and centimetre sized.
  for (int b = 0; b < 10; ++b) {
    const double mx = m.shapedirs.select(2, b).norm(2, 1).max().item<double>();
    EXPECT_GT(mx, 0.003) << b;
    EXPECT_LT(mx, 0.08) << b;
  }
}

TEST(SyntheticModel, JointRegressorTracksShapedBodies) {
  const auto& m = model();
  for (int trial = 0; trial < 5; ++trial) {
    // Fixed pseudo-random betas within ±2 standard deviations.
    auto betas = 2 * torch::sin(torch::arange(10, torch::kFloat64) * (1.7 * (trial + 1)) + trial);
    auto v = m.v_template + torch::einsum("vdb,b->vd", {m.shapedirs, betas});
    auto J = torch::matmul(m.J_regressor, v);
    EXPECT_GT(x(J, 1), 0.03);
    EXPECT_LT(x(J, 2), -0.03);
    EXPECT_LT(y(J, 4), y(J, 1) - 0.25);
    EXPECT_LT(y(J, 12), y(J, 15));
    EXPECT_GT(x(J, 18), x(J, 16) + 0.15);
    // Each joint stays inside the body: within a limb radius of its nearest vertex.
    auto d = torch::cdist(J, v).min(1);
    EXPECT_LT(std::get<0>(d).max().item<double>(), 0.16);
  }
  // Taller body, joints spread apart vertically.
  auto v_tall = m.v_template + 2 * m.shapedirs.select(2, 0);
  auto J0 = torch::matmul(m.J_regressor, m.v_template);
  auto J1 = torch::matmul(m.J_regressor, v_tall);
  EXPECT_GT(y(J1, 15) - y(J1, 7), y(J0, 15) - y(J0, 7) + 0.05);
}

TEST(SyntheticModel, BlendShapesAreSmoothAndSmall) {
  SyntheticModelOptions opts;
  opts.num_betas(30);
  const auto m = make_synthetic_model(opts);
  auto faces = faces_of(m);
  auto parts = synthetic_model_parts();
  const int64_t part_faces = parts.back().first_face + parts.back().num_faces;  // leave out connectors
  auto v = m.v_template.accessor<double, 2>();
  auto sd = m.shapedirs.accessor<double, 3>();
  auto pd = m.posedirs.accessor<double, 3>();
  double worst_sd = 0, worst_pd = 0;
  for (int64_t i = 0; i < part_faces; ++i) {
    for (int k = 0; k < 3; ++k) {
      const int64_t a = faces[i][k], b = faces[i][(k + 1) % 3];
      double len = 0;
      for (int d = 0; d < 3; ++d) len += (v[a][d] - v[b][d]) * (v[a][d] - v[b][d]);
      len = std::sqrt(len);
      for (int d = 0; d < 3; ++d) {
        for (int64_t s = 0; s < 30; ++s) worst_sd = std::max(worst_sd, std::abs(sd[a][d][s] - sd[b][d][s]) / len);
        for (int64_t p = 0; p < 207; ++p) worst_pd = std::max(worst_pd, std::abs(pd[a][d][p] - pd[b][d][p]) / len);
      }
    }
  }
  // Neighbouring vertices move together: the change per metre of surface is bounded.
  EXPECT_LT(worst_sd, 0.6);
  EXPECT_LT(worst_pd, 2.0);
  // Pose correctives are millimetre scale, present around joints only.
  const double pmax = m.posedirs.abs().max().item<double>();
  EXPECT_GT(pmax, 1e-3);
  EXPECT_LT(pmax, 0.02);
  auto moving = (m.posedirs.abs().amax({1, 2}) > 0).sum().item<int64_t>();
  EXPECT_GT(moving, 500);
  EXPECT_LT(moving, 6890);
  // Random directions (10..) are centimetre scale.
  EXPECT_LT(m.shapedirs.slice(2, 10).abs().max().item<double>(), 0.03);
  EXPECT_GT(m.shapedirs.slice(2, 10).abs().max().item<double>(), 1e-3);
}

TEST(SyntheticModel, IsDeterministicForASeed) {
  SyntheticModelOptions opts;
  opts.num_betas(20);
  opts.seed(42);
  const auto a = make_synthetic_model(opts), b = make_synthetic_model(opts);
  for (auto [x1, x2] : std::vector<std::pair<at::Tensor, at::Tensor>>{
           {a.v_template, b.v_template}, {a.shapedirs, b.shapedirs}, {a.posedirs, b.posedirs},
           {a.J_regressor, b.J_regressor}, {a.weights, b.weights}, {a.kintree_table, b.kintree_table},
           {a.faces, b.faces}, {a.cocoplus_regressor, b.cocoplus_regressor}}) {
    ASSERT_TRUE(torch::equal(x1, x2));
  }
  // The seed only changes the random directions.
  opts.seed(43);
  const auto c = make_synthetic_model(opts);
  EXPECT_TRUE(torch::equal(a.v_template, c.v_template));
  EXPECT_TRUE(torch::equal(a.shapedirs.slice(2, 0, 10), c.shapedirs.slice(2, 0, 10)));
  EXPECT_FALSE(torch::equal(a.shapedirs.slice(2, 10), c.shapedirs.slice(2, 10)));
  // Fewer betas is a prefix of more betas.
  EXPECT_TRUE(torch::equal(model().shapedirs, make_synthetic_model().shapedirs));
  EXPECT_TRUE(torch::equal(a.shapedirs.slice(2, 0, 10), model().shapedirs));
}

TEST(SyntheticModel, AcceptsUpToThreeHundredBetas) {
  SyntheticModelOptions opts;
  opts.num_betas(300);
  const auto m = make_synthetic_model(opts);
  EXPECT_EQ(m.shapedirs.sizes(), (std::vector<int64_t>{6890, 3, 300}));
  EXPECT_TRUE(torch::isfinite(m.shapedirs).all().item<bool>());
  EXPECT_NO_THROW(m.validate());
  opts.num_betas(0);
  EXPECT_EQ(make_synthetic_model(opts).shapedirs.size(2), 0);
  opts.num_betas(301);
  EXPECT_THROW(make_synthetic_model(opts), ConfigError);
  opts.num_betas(-1);
  EXPECT_THROW(make_synthetic_model(opts), ConfigError);
  opts.num_betas(10);
  opts.height_m(0);
  EXPECT_THROW(make_synthetic_model(opts), ConfigError);
}

TEST(SyntheticModel, DescribesItselfAsNotSmpl) {
  const std::string d = describe_synthetic_model();
  EXPECT_NE(d.find("not SMPL"), std::string::npos);
  EXPECT_NE(d.find("6890"), std::string::npos);
  EXPECT_EQ(model().source, "<synthetic>");
}

}  // namespace
}  // namespace smplcap::body
