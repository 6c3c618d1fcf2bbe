// SPDX-License-Identifier: BSD-3-Clause
// Motion outputs: SMPL → BVH round trip, Euler unwrapping, root motion, fusion, the paper's comparison,
// overlays. Expectations come from the SMPL forward (lbs) against the BVH reader's own forward kinematics,
// closed forms, and independent error statistics computed here.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>

#include "body/body_fixture.h"
#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/body/smpl.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/eval/metrics.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/mocap/compare.h"
#include "smplcap/io/bvh.h"
#include "smplcap/core/log.h"
#include "smplcap/mocap/fuse.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/mocap/outputs.h"
#include "smplcap/io/image.h"
#include "smplcap/render/overlay.h"
#include "smplcap/render/plot.h"
#include "smplcap/render/rasterizer.h"
#include "test_util.h"

using namespace smplcap;
namespace fs = std::filesystem;

namespace {
const auto f64 = torch::kDouble;

const body::SMPL& model() {
  static const body::SMPL m(smplcap::testing::synthetic_model(), 10, torch::kDouble);
  return m;
}

// BVH joint j → SMPL joint index, by name.
std::vector<int64_t> smpl_index(const io::Bvh& b) {
  std::vector<int64_t> idx;
  const auto& names = body::smpl_joint_names();
  for (const auto& j : b.joints) idx.push_back(std::find(names.begin(), names.end(), j.name) - names.begin());
  return idx;
}

at::Tensor reorder(const at::Tensor& smpl_joints, const std::vector<int64_t>& idx) {
  return smpl_joints.index_select(1, torch::tensor(idx, torch::kLong));
}

// A smooth analytic motion at times `t` [T] (s): right arm raising, right knee bending, a slow
// walk forward and a turn; left leg straight. Poses [T, 72], transl [T, 3] (world, y up).
std::pair<at::Tensor, at::Tensor> motion_at(const at::Tensor& t, double turn = 0.4) {
  const int64_t T = t.size(0);
  at::Tensor pose = torch::zeros({T, 24, 3}, f64), transl = torch::zeros({T, 3}, f64);
  pose.select(1, 0).select(1, 1).copy_(turn * torch::sin(0.7 * t));                 // yaw
  pose.select(1, 17).select(1, 2).copy_(0.3 + 0.9 * torch::sin(2.1 * t));           // right shoulder
  pose.select(1, 19).select(1, 1).copy_(-0.4 * (1 + torch::sin(1.3 * t)));          // right elbow
  pose.select(1, 5).select(1, 0).copy_(0.35 * (1 + torch::sin(1.7 * t + 0.5)));     // right knee
  pose.select(1, 2).select(1, 0).copy_(-0.2 * (1 + torch::sin(1.7 * t + 0.5)));     // right hip
  transl.select(1, 0).copy_(0.2 * torch::sin(0.5 * t));
  transl.select(1, 1).fill_(0.9);
  transl.select(1, 2).copy_(0.3 * t);
  return {pose.view({T, 72}), transl};
}
}  // namespace

TEST(BvhExport, JointPositionsEqualSmplJoints) {
  const int64_t T = 12;
  at::Tensor poses = smplcap::testing::random_pose(T, 0.8, 3).view({T, 72});
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 4);
  at::Tensor transl = torch::randn({T, 3}, at::detail::createCPUGenerator(5), torch::TensorOptions().dtype(f64));
  body::SMPLInput in;
  in.pose = poses;
  in.betas = betas.expand({T, 10});
  in.transl = transl;
  at::Tensor joints = model().forward_joints(in).joints;
  const double size = (joints[0].amax(0) - joints[0].amin(0)).max().item<double>();
  const std::string dir = smplcap::testing::temp_dir("bvh_export");
  for (const auto& [order, unit] : std::vector<std::pair<std::string, std::string>>{{"ZXY", "cm"}, {"XYZ", "m"}, {"YXZ", "cm"}}) {
    io::Bvh b = mocap::smpl_motion_to_bvh(model(), betas, poses, transl, mocap::BvhExportOptions().order(order).unit(unit));
    const std::string path = dir + "/m_" + order + ".bvh";
    io::write_bvh(b, path, io::BvhWriteOptions().precision(6));
    io::Bvh r = io::read_bvh(path);
    ASSERT_EQ(r.joints.size(), 24u);
    EXPECT_EQ(r.num_frames, T);
    EXPECT_NEAR(r.frame_time, 1.0 / 30.0, 1e-9);
    EXPECT_EQ(r.joints[1].channels[0], std::string(1, order[0]) + "rotation");
    const double scale = unit == "cm" ? 100.0 : 1.0;
    at::Tensor pos = body::bvh_global_positions(r) / scale;
    const double err = (pos - reorder(joints, smpl_index(r))).abs().max().item<double>();
    EXPECT_LT(err, 1e-4 * size) << order << " " << unit;
  }
  EXPECT_THROW(mocap::smpl_motion_to_bvh(model(), betas, poses, transl, mocap::BvhExportOptions().order("ZZY")), ConfigError);
  EXPECT_THROW(mocap::smpl_motion_to_bvh(model(), betas, poses.narrow(1, 0, 70), transl), ConfigError);
  EXPECT_THROW(mocap::smpl_motion_to_bvh(model(), betas, poses, transl, mocap::BvhExportOptions().unit("inch")), ConfigError);
}

TEST(BvhExport, EulerUnwrapKeepsRotationsAndRemovesJumps) {
  // The root turns twice around the vertical and tumbles: principal angles jump, unwrapped must not.
  const int64_t T = 200;
  at::Tensor t = torch::linspace(0, 1, T, f64);
  at::Tensor angles = torch::stack({720 * t, 60 * torch::sin(6 * t), 170 * torch::sin(3 * t)}, 1);
  at::Tensor R = geometry::euler_to_matrix(angles, "ZXY");
  at::Tensor raw = geometry::matrix_to_euler(R, "ZXY");
  at::Tensor un = geometry::unwrap_euler(raw);
  EXPECT_GT((raw.diff(1, 0)).abs().max().item<double>(), 180.0);  // the principal angles do jump
  EXPECT_LT((un.diff(1, 0)).abs().max().item<double>(), 30.0);
  EXPECT_LT((geometry::euler_to_matrix(un, "ZXY") - R).abs().max().item<double>(), 1e-9);
}

TEST(BvhExport, CaptureResultRootMotionIsMetric) {
  const int64_t T = 40;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t);
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 7) * 0.5;
  io::CaptureResult r = mocap::synthetic_capture_result(model(), poses, betas, transl,
                                                          mocap::SyntheticCameraOptions().focal(900));
  r.height = 1.7;
  const std::string path = smplcap::testing::temp_dir("capture_bvh") + "/result.h5";
  io::write_capture_result(path, r);
  io::CaptureResult back = io::read_capture_result(path);
  EXPECT_TRUE(torch::allclose(back.poses, r.poses, 1e-5, 1e-5));
  io::Bvh b = mocap::capture_result_to_bvh(model(), back, {}, mocap::RootMotionOptions().focal(900));
  at::Tensor pos = body::bvh_global_positions(b) / 100.0;
  body::SMPLInput in;
  in.pose = poses;
  in.betas = betas.expand({T, 10});
  in.transl = transl;
  at::Tensor gt = reorder(model().forward_joints(in).joints, smpl_index(b));
  // Same motion up to the grounding/centring shift (float32 file: 1e-4 m).
  at::Tensor d = pos - gt;
  EXPECT_LT((d - d[0][0]).abs().max().item<double>(), 2e-4);
  // Grounded: the lowest sole touches y = 0, so the lowest joint is a few cm above it.
  const double low = pos.select(2, 1).min().item<double>();
  EXPECT_GT(low, 0.0);
  EXPECT_LT(low, 0.2);
  EXPECT_THROW(io::read_capture_result(smplcap::testing::temp_dir("capture_bvh_missing") + "/none.h5"), IoError);
}

TEST(RootMotion, EstimatesTheVerticalUnderATiltedCamera) {
  // Straight legs, the right arm raising, the subject turning a little: seen by a camera pitched
  // 10 degrees down. The world motion must be the ground truth's up to a shift (heights included)
  // with up "body"; with "camera" (level assumed) the raised wrist's height is off by centimetres.
  const int64_t T = 60;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t, 0.3);
  poses.narrow(1, 2 * 3, 3).zero_();  // right hip
  poses.narrow(1, 5 * 3, 3).zero_();  // right knee
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 11) * 0.5;
  body::SMPLInput in;
  in.pose = poses;
  in.betas = betas.expand({T, 10});
  in.transl = transl;
  at::Tensor gt = model().forward_joints(in).joints;
  for (double pitch : {10.0, -6.0}) {
    io::CaptureResult r = mocap::synthetic_capture_result(model(), poses, betas, transl,
                                                          mocap::SyntheticCameraOptions().pitch_deg(pitch));
    const auto root = mocap::RootMotionOptions().focal(1000).center(false);
    mocap::WorldMotion w = mocap::world_motion(model(), r, root);
    EXPECT_EQ(w.up_frames, T);
    EXPECT_NEAR(w.tilt_deg, std::abs(pitch), 0.05);
    at::Tensor d = w.joints - gt;
    EXPECT_LT((d - d[0][0]).abs().max().item<double>(), 1e-6) << "pitch " << pitch;
    mocap::WorldMotion level = mocap::world_motion(model(), r, mocap::RootMotionOptions(root).up("camera"));
    EXPECT_EQ(level.up_frames, 0);
    EXPECT_NEAR(level.tilt_deg, 0.0, 1e-9);
    at::Tensor hw = level.joints.select(1, 21).select(1, 1), hg = gt.select(1, 21).select(1, 1);
    at::Tensor dh = (hw - hg) - (hw - hg)[0];
    EXPECT_GT(dh.abs().max().item<double>(), 0.02) << "pitch " << pitch;
  }
  // Kneeling throughout: no standing frame, the camera is taken as level.
  at::Tensor bent = poses.clone();
  bent.select(1, 4 * 3).fill_(1.2);
  bent.select(1, 5 * 3).fill_(1.2);
  io::CaptureResult k = mocap::synthetic_capture_result(model(), bent, betas, transl, mocap::SyntheticCameraOptions().pitch_deg(10));
  mocap::WorldMotion wk = mocap::world_motion(model(), k, mocap::RootMotionOptions().focal(1000));
  EXPECT_EQ(wk.up_frames, 0);
  EXPECT_NEAR(wk.tilt_deg, 0.0, 1e-9);
  EXPECT_THROW(mocap::world_motion(model(), k, mocap::RootMotionOptions().up("sky")), ConfigError);
}

TEST(RootMotion, OneShapeTheHeightTermsWhenTheHeightIsKnown) {
  // Per-frame shapes differ (as a refinement leaves them); with the height known, every frame of the
  // world motion and the BVH takes the T-pose frame's, whose height is the subject's.
  const int64_t T = 20;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t, 0.0);
  at::Tensor betas = smplcap::testing::random_betas(T, 10, 3) * 0.8;
  io::CaptureResult r = mocap::synthetic_capture_result(model(), poses, betas, transl);
  r.tpose_frame = 7;
  mocap::WorldMotion mean_shape = mocap::world_motion(model(), r);
  EXPECT_EQ(mean_shape.shape_frame, -1);  // height unknown: the mean
  EXPECT_LT((mean_shape.betas - betas.mean(0, true)).abs().max().item<double>(), 1e-12);
  r.height = model().height(betas.narrow(0, 7, 1)).item<double>();
  mocap::WorldMotion w = mocap::world_motion(model(), r);
  EXPECT_EQ(w.shape_frame, 7);
  EXPECT_TRUE(w.metric);
  EXPECT_LT((w.betas - betas.narrow(0, 7, 1)).abs().max().item<double>(), 1e-12);
  EXPECT_NEAR(model().height(w.betas.to(model().dtype())).item<double>(), r.height, 1e-9);
  // The BVH's skeleton is that shape's: its rest offsets are the T-pose frame's bones.
  io::Bvh b = mocap::capture_result_to_bvh(model(), r);
  body::SMPLInput rin;
  rin.betas = betas.narrow(0, 7, 1);
  at::Tensor J = model().forward_joints(rin).joints[0];
  const auto idx = smpl_index(b);
  for (size_t j = 1; j < b.joints.size(); ++j) {
    const int64_t parent = idx[static_cast<size_t>(b.joints[j].parent)];
    at::Tensor bone = (J[idx[j]] - J[parent]) * 100.0;
    at::Tensor off = torch::tensor({b.joints[j].offset[0], b.joints[j].offset[1], b.joints[j].offset[2]}, f64);
    EXPECT_LT((bone - off).abs().max().item<double>(), 1e-4) << b.joints[j].name;
  }
}

TEST(Fuse, RotationAverageClosedForms) {
  // Two rotations about one axis: the chordal mean with equal weights is the half-angle rotation.
  at::Tensor a = geometry::euler_to_matrix(torch::tensor({{10.0, 0.0, 0.0}}, f64), "ZXY");
  at::Tensor b = geometry::euler_to_matrix(torch::tensor({{70.0, 0.0, 0.0}}, f64), "ZXY");
  at::Tensor m = geometry::rotation_average(torch::stack({a, b}), torch::tensor({0.5, 0.5}, f64));
  EXPECT_LT((m - geometry::euler_to_matrix(torch::tensor({{40.0, 0.0, 0.0}}, f64), "ZXY")).abs().max().item<double>(), 1e-12);
  // Axis-angle averaging of ±179° rotations about z would give identity; rotation averaging gives 180°.
  at::Tensor c = geometry::euler_to_matrix(torch::tensor({{179.0, 0.0, 0.0}}, f64), "ZXY");
  at::Tensor e = geometry::euler_to_matrix(torch::tensor({{-179.0, 0.0, 0.0}}, f64), "ZXY");
  at::Tensor m2 = geometry::rotation_average(torch::stack({c, e}), torch::tensor({1.0, 1.0}, f64));
  EXPECT_LT((m2 - geometry::euler_to_matrix(torch::tensor({{180.0, 0.0, 0.0}}, f64), "ZXY")).abs().max().item<double>(), 1e-9);
  EXPECT_THROW(geometry::rotation_average(torch::stack({a, b}), torch::tensor({0.5}, f64)), ConfigError);
}

TEST(Fuse, TwoNoisyCamerasBeatEachAlone) {
  const int64_t T = 60;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t);
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 9) * 0.5;
  auto camA = mocap::SyntheticCameraOptions(), camB = mocap::SyntheticCameraOptions().yaw_deg(40);
  io::CaptureResult gtA = mocap::synthetic_capture_result(model(), poses, betas, transl, camA);
  io::CaptureResult gtB = mocap::synthetic_capture_result(model(), poses, betas, transl, camB);
  auto noisy = [&](io::CaptureResult r, uint64_t seed) {
    auto g = at::detail::createCPUGenerator(seed);
    r.poses = r.poses + 0.08 * torch::randn({T, 72}, g, torch::TensorOptions().dtype(f64));
    r.betas = r.betas + 0.2 * torch::randn({T, 10}, g, torch::TensorOptions().dtype(f64));
    r.theta = at::Tensor();  // poses and betas changed: theta is derived again
    r.derive_parameters();
    body::SMPLInput in;
    in.pose = r.poses;
    in.betas = r.betas;
    auto out = model().forward_joints(in);
    r.joints = out.joints;
    r.keypoints = out.keypoints;
    return r;
  };
  io::CaptureResult a = noisy(gtA, 11), b = noisy(gtB, 12);
  auto err = [&](const io::CaptureResult& r, const io::CaptureResult& gt) {  // root-relative MPJPE, mm
    at::Tensor p = r.joints - r.joints.narrow(1, 0, 1), g = gt.joints - gt.joints.narrow(1, 0, 1);
    return (p - g).norm(2, -1).mean().item<double>() * 1000.0;
  };
  const mocap::FuseResult rep = mocap::fuse_results(model(), {a, b}, mocap::FuseOptions().weights({0.5, 0.5}));
  const io::CaptureResult& f = rep.result;
  const double ea = err(a, gtA), eb = err(b, gtB), ef = err(f, gtA);
  std::printf("fusion MPJPE (root-relative, mm): camera A %.2f, camera B %.2f, fused %.2f\n", ea, eb, ef);
  EXPECT_LT(ef, 0.85 * std::min(ea, eb));
  // The estimated relative rotation is the cameras' (R_A R_Bᵀ) up to the noise.
  at::Tensor RA = mocap::synthetic_camera_rotation(camA), RB = mocap::synthetic_camera_rotation(camB);
  EXPECT_LT((rep.relative_rotations[1] - torch::matmul(RA, RB.t())).abs().max().item<double>(), 0.05);
  // Noise-free inputs fuse to the ground truth; given extrinsics give the same.
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel l, const std::string& m) {
    if (l == LogLevel::Warning) warnings.push_back(m);
  });
  io::CaptureResult exact = mocap::fuse_results(model(), {gtA, gtB}, mocap::FuseOptions().extrinsics(torch::stack({RA, RB}))).result;
  EXPECT_TRUE(warnings.empty()) << warnings[0];  // same frame counts: nothing to say
  EXPECT_LT((exact.joints - gtA.joints).abs().max().item<double>(), 1e-9);
  // Frame offsets: B starting 5 frames later fuses on the overlap.
  io::CaptureResult late = gtB.slice_frames(5, T - 5);
  late.joints = late.keypoints = late.keypoints_2d = late.crop_to_image = at::Tensor();
  late.frame_index = torch::arange(T - 5, torch::kLong);
  const mocap::FuseResult rep2 = mocap::fuse_results(model(), {gtA, late}, mocap::FuseOptions().frame_offsets({0, -5}));
  const io::CaptureResult& f2 = rep2.result;
  set_log_sink(nullptr);
  // Different frame counts are fused over the shared frames, with a warning naming both counts.
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("fuse: the results have different frame counts ("), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find(": " + std::to_string(T) + ", "), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find(": " + std::to_string(T - 5) + "); fusing only the " + std::to_string(T - 5) +
                             " frames they share (reference frames 5.." + std::to_string(T - 1) + ")"),
            std::string::npos)
      << warnings[0];
  EXPECT_EQ(rep2.first_frame, 5);
  EXPECT_EQ(f2.num_frames(), T - 5);
  EXPECT_LT((f2.joints - gtA.joints.narrow(0, 5, T - 5)).abs().max().item<double>(), 1e-6);
  EXPECT_THROW(mocap::fuse_results(model(), {a}), ConfigError);
  // Stale parameters are refused: poses changed without deriving theta again.
  io::CaptureResult stale = a;
  stale.poses = stale.poses + 0.1;
  EXPECT_THROW(mocap::fuse_results(model(), {stale, b}), ConfigError);
  EXPECT_THROW(mocap::fuse_results(model(), {a, b}, mocap::FuseOptions().weights({1, -1})), ConfigError);
}

TEST(Compare, RecoversTimeShiftAndKnownError) {
  // Ours: 30 fps, 6 s. Reference: 60 fps, its clock 0.4 s ahead, root raised by e(t) = 3 + 2 sin cm.
  const double tau = 0.4;
  at::Tensor t = torch::arange(180, f64) / 30.0;
  auto [poses, transl] = motion_at(t, 0.0);
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 21) * 0.5;
  io::CaptureResult ours = mocap::synthetic_capture_result(model(), poses, betas, transl);
  ours.source = "synthetic";
  at::Tensor tr = torch::arange(400, f64) / 60.0;
  auto [rp, rt] = motion_at(tr - tau, 0.0);
  at::Tensor e = 0.03 + 0.02 * torch::sin(2 * M_PI * tr / 1.3);
  rt.select(1, 1).add_(e);
  io::Bvh ref = mocap::smpl_motion_to_bvh(model(), betas, rp, rt, mocap::BvhExportOptions().fps(60));
  ref.source = "reference";
  // The camera is level here; the right knee bends, so the body's plumb line would tilt the frame
  // by a fraction of a degree (RootMotionOptions::up): measure against the level camera.
  const auto level = mocap::RootMotionOptions().up("camera").focal(1000);
  mocap::Comparison c = mocap::compare_to_reference(model(), ours, ref, mocap::CompareOptions().root(level));
  EXPECT_NEAR(c.time_offset_s, tau, 0.005);
  EXPECT_GT(c.correlation, 0.99);
  // Expected wrist-height deviation: e at the reference time minus the floor shift min e (the left
  // ankle, straight leg, is always the lowest), on the frames the two share.
  at::Tensor tq = t + tau;
  at::Tensor keep = tq <= tr[-1];
  at::Tensor dev = ((0.03 + 0.02 * torch::sin(2 * M_PI * tq / 1.3)) - e.min()).masked_select(keep) * 100.0;
  ASSERT_EQ(c.frames, dev.size(0));
  ASSERT_EQ(c.measures.size(), 2u);
  const auto& h = c.measures[0];
  EXPECT_EQ(h.name, "height");
  EXPECT_NEAR(h.max, dev.max().item<double>(), 0.02);
  EXPECT_NEAR(h.mean, dev.mean().item<double>(), 0.02);
  EXPECT_NEAR(h.variance, dev.var(false).item<double>(), 0.02);
  const auto& k = c.measures[1];
  EXPECT_EQ(k.name, "knee_angle");
  EXPECT_LT(k.max, 0.1);
  EXPECT_TRUE(c.has_lsp14);
  EXPECT_LT(c.mpjpe_mm, 5.0);
  EXPECT_LT(c.pa_mpjpe_mm, 5.0);
  EXPECT_LT(c.world_mpjpe_mm, 25.0);  // the reference's root is raised by 3 + 2 sin cm (floors matched)
  EXPECT_NEAR(c.heading_deg, 0.0, 0.5);
  // The standard metrics are smplcap::eval's.
  EXPECT_NEAR(c.mpjpe_mm,
              eval::mpjpe(c.ours_lsp14, c.reference_lsp14, eval::MetricOptions().root_joints(eval::kLspMidHip))
                      .mean()
                      .item<double>() * 1000.0,
              1e-9);
  EXPECT_NEAR(c.pa_mpjpe_mm, eval::pa_mpjpe(c.ours_lsp14, c.reference_lsp14).mean().item<double>() * 1000.0, 1e-9);
  {
    // A given offset of 1 s puts our last frames past the reference's end: the acceleration error
    // counts only the frames whose three neighbours are on the overlap (eval::accel_error's valid).
    mocap::Comparison late =
        mocap::compare_to_reference(model(), ours, ref, mocap::CompareOptions().time_offset_s(1.0).root(level));
    ASSERT_LT(late.frames, t.size(0));
    ASSERT_GE(late.frames, 3);
    EXPECT_TRUE(std::isfinite(late.accel_error_mm));
    auto centred = [](const at::Tensor& x) { return x - x.index_select(1, torch::tensor(eval::kLspMidHip)).mean(1, true); };
    EXPECT_NEAR(late.accel_error_mm,
                eval::finite_mean(eval::accel_error(centred(late.ours_lsp14), centred(late.reference_lsp14))) * 1000.0, 1e-9);
    EXPECT_EQ(late.accel_frames, late.frames - 2);
  }
  EXPECT_NE(c.to_json().find("time_offset_s"), std::string::npos);
  std::printf("%s", c.to_text().c_str());
  const std::string dir = smplcap::testing::temp_dir("compare");
  io::write_image(dir + "/wrist.png", render::plot_comparison(h.time, h.ours, h.reference,
                                                                  render::PlotOptions().title("right wrist height").ylabel("cm")));
  EXPECT_THROW(mocap::compare_to_reference(model(), ours, ref, mocap::CompareOptions().joint("tail")), ConfigError);
}

TEST(Compare, AlignsTheWorldHeadingAndMatchesFramesByTime) {
  // Ours seen by a camera 60 degrees round the subject: our world frame (the camera's, turned y up)
  // differs from the reference's by a turn about the vertical and a horizontal shift.
  const int64_t T = 120;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t, 0.4);
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 5) * 0.5;
  io::Bvh ref = mocap::smpl_motion_to_bvh(model(), betas, poses, transl, mocap::BvhExportOptions().fps(30));
  ref.source = "reference";
  // Jitter on the right elbow of ours only (a known, non-zero acceleration error).
  at::Tensor noisy = poses.clone();
  at::Tensor jitter = 0.05 * torch::sin(2.4 * torch::arange(T, f64));
  noisy.select(1, 19 * 3 + 1).add_(jitter);
  io::CaptureResult ours = mocap::synthetic_capture_result(model(), noisy, betas, transl,
                                                           mocap::SyntheticCameraOptions().yaw_deg(60));
  ours.source = "ours";
  const auto given = mocap::CompareOptions().time_offset_s(0).root(mocap::RootMotionOptions().focal(1000));
  mocap::Comparison c = mocap::compare_to_reference(model(), ours, ref, given);
  EXPECT_NEAR(std::abs(c.heading_deg), 60.0, 0.5);
  EXPECT_LT(c.mpjpe_mm, 15.0);
  EXPECT_LT(c.world_mpjpe_mm, 15.0);
  mocap::Comparison raw = mocap::compare_to_reference(model(), ours, ref, mocap::CompareOptions(given).align("none"));
  EXPECT_GT(raw.mpjpe_mm, 3 * c.mpjpe_mm);  // the 60 degree turn is what the alignment removes
  EXPECT_NEAR(raw.measures[0].mean, c.measures[0].mean, 1e-9);  // heights do not depend on it
  EXPECT_THROW(mocap::compare_to_reference(model(), ours, ref, mocap::CompareOptions(given).align("scale")), ConfigError);

  // Frames 50..59 missing from ours (frame_index keeps the original numbers): matched by time, the
  // 3D error stays that of the full result; accelerations across the gap are left out.
  at::Tensor keep = torch::cat({torch::arange(0, 50), torch::arange(60, T)});
  io::CaptureResult gap = ours.select_frames(keep);
  ASSERT_EQ(gap.frame_index[50].item<int64_t>(), 60);
  mocap::Comparison g = mocap::compare_to_reference(model(), gap, ref, given);
  ASSERT_EQ(g.frames, T - 10);
  EXPECT_NEAR(g.heading_deg, c.heading_deg, 0.05);
  EXPECT_NEAR(g.mpjpe_mm, c.mpjpe_mm, 1.0);
  EXPECT_EQ(g.accel_frames, (50 - 2) + (60 - 2));
  // Second implementation: root-relative second differences at frames with both neighbours present.
  auto A = g.ours_lsp14.accessor<double, 3>();
  auto B = g.reference_lsp14.accessor<double, 3>();
  auto F = g.frame_index.accessor<int64_t, 1>();
  double sum = 0;
  int64_t n = 0;
  for (int64_t k = 1; k + 1 < g.frames; ++k) {
    if (F[k - 1] != F[k] - 1 || F[k + 1] != F[k] + 1) continue;
    double e = 0;
    for (int j = 0; j < 14; ++j) {
      double d2 = 0;
      for (int x = 0; x < 3; ++x) {
        auto acc = [&](auto& P, int64_t i) { return P[i][j][x] - 0.5 * (P[i][2][x] + P[i][3][x]); };
        const double a = acc(A, k - 1) - 2 * acc(A, k) + acc(A, k + 1);
        const double b = acc(B, k - 1) - 2 * acc(B, k) + acc(B, k + 1);
        d2 += (a - b) * (a - b);
      }
      e += std::sqrt(d2) / 14.0;
    }
    sum += e;
    ++n;
  }
  ASSERT_EQ(n, g.accel_frames);
  EXPECT_NEAR(g.accel_error_mm, 1000.0 * sum / static_cast<double>(n), 1e-6);
  EXPECT_GT(g.accel_error_mm, 0.5);  // the jitter is seen
  EXPECT_NEAR(g.accel_error_mm, c.accel_error_mm, 0.15 * c.accel_error_mm);
}

TEST(Compare, FootSkatingIsOurAnkleSpeedWhileTheReferenceFootRests) {
  // The reference stands still (arms moving); ours slides sideways by 2 mm per frame: skating 2.
  const int64_t T = 60;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t, 0.0);
  poses.narrow(1, 2 * 3, 3).zero_();
  poses.narrow(1, 5 * 3, 3).zero_();
  transl.select(1, 0).zero_();
  transl.select(1, 2).zero_();
  at::Tensor betas = torch::zeros({1, 10}, f64);
  io::Bvh ref = mocap::smpl_motion_to_bvh(model(), betas, poses, transl, mocap::BvhExportOptions().fps(30));
  at::Tensor slide = transl.clone();
  slide.select(1, 0).copy_(0.002 * torch::arange(T, f64));
  io::CaptureResult ours = mocap::synthetic_capture_result(model(), poses, betas, slide);
  const auto o = mocap::CompareOptions().time_offset_s(0).root(mocap::RootMotionOptions().focal(1000));
  mocap::Comparison c = mocap::compare_to_reference(model(), ours, ref, o);
  EXPECT_EQ(c.contact_steps, 2 * (T - 1));
  EXPECT_NEAR(c.foot_skating_mm, 2.0, 0.05);
  mocap::Comparison still = mocap::compare_to_reference(model(), mocap::synthetic_capture_result(model(), poses, betas, transl), ref, o);
  EXPECT_LT(still.foot_skating_mm, 0.05);
  // A reference walking on (10 mm/frame) is never in contact by this test: no steps, NaN.
  at::Tensor walk = transl.clone();
  walk.select(1, 2).copy_(0.01 * torch::arange(T, f64));
  io::Bvh moving = mocap::smpl_motion_to_bvh(model(), betas, poses, walk, mocap::BvhExportOptions().fps(30));
  mocap::Comparison w = mocap::compare_to_reference(model(), ours, moving, o);
  EXPECT_EQ(w.contact_steps, 0);
  EXPECT_TRUE(std::isnan(w.foot_skating_mm));
}

TEST(Fuse, KeepsEveryFieldOfTheReferenceThroughTheFile) {
  const int64_t T = 12;
  at::Tensor t = torch::arange(T, f64) / 30.0;
  auto [poses, transl] = motion_at(t);
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 5) * 0.5;
  auto cam = mocap::SyntheticCameraOptions();
  io::CaptureResult a = mocap::synthetic_capture_result(model(), poses, betas, transl, cam);
  io::CaptureResult b = mocap::synthetic_capture_result(model(), poses, betas, transl, cam.yaw_deg(30));
  // What a capture writes besides the refined fit (the reference's, kept by the fusion).
  a.theta_init = a.theta + 0.01;
  a.joints_init = a.joints + 0.02;
  a.keypoints_2d_init = a.keypoints_2d + 1.0;
  a.detections = torch::cat({a.keypoints_2d, torch::full({T, 19, 1}, 0.9, f64)}, 2);
  a.loss["total"] = torch::rand({1, 4}, f64);
  a.fps = 25;
  a.smplcap_version = "0.0.test";
  a.height = 1.7;
  const std::string dir = smplcap::testing::temp_dir("fuse_fields");
  io::write_capture_result(dir + "/a.h5", a);
  io::write_capture_result(dir + "/b.h5", b);
  io::CaptureResult f = mocap::fuse_results(
      model(), {io::read_capture_result(dir + "/a.h5"), io::read_capture_result(dir + "/b.h5")},
      mocap::FuseOptions().frame_offsets({0, 2})).result;
  io::write_capture_result(dir + "/fused.h5", f);
  io::CaptureResult back = io::read_capture_result(dir + "/fused.h5");
  const int64_t n = T - 2;
  ASSERT_EQ(back.num_frames(), n);
  EXPECT_TRUE(torch::allclose(back.theta_init, a.theta_init.narrow(0, 0, n), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(back.poses_init, a.theta_init.narrow(0, 0, n).narrow(1, 3, 72), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(back.joints_init, a.joints_init.narrow(0, 0, n), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(back.keypoints_2d_init, a.keypoints_2d_init.narrow(0, 0, n), 1e-4, 1e-3));
  EXPECT_TRUE(torch::allclose(back.detections, a.detections.narrow(0, 0, n), 1e-4, 1e-3));
  EXPECT_TRUE(torch::allclose(back.loss.at("total"), a.loss.at("total"), 1e-6, 1e-6));
  EXPECT_DOUBLE_EQ(back.fps, 25);
  EXPECT_DOUBLE_EQ(back.height, 1.7);
  EXPECT_EQ(back.smplcap_version, "0.0.test");
  // theta is the fused fit's (cameras | poses | betas), not the reference's.
  EXPECT_TRUE(torch::allclose(back.theta, torch::cat({back.cameras, back.poses, back.betas}, 1), 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(back.poses, f.poses, 1e-5, 1e-5));
}

TEST(Overlay, SilhouetteCoversThePerspectiveRendering) {
  // Ground truth rendered with the pinhole camera vs our overlay placed by the weak-perspective fit.
  const int64_t T = 3;
  at::Tensor t = torch::arange(T, f64) / 3.0;
  auto [poses, transl] = motion_at(t);
  at::Tensor betas = smplcap::testing::random_betas(1, 10, 31) * 0.5;
  auto cam = mocap::SyntheticCameraOptions().width(320).height(240).focal(500);
  io::CaptureResult r = mocap::synthetic_capture_result(model(), poses, betas, transl, cam);
  at::Tensor R = mocap::synthetic_camera_rotation(cam);
  at::Tensor C = torch::tensor({0.0, cam.camera_height(), cam.distance()}, f64);
  body::SMPLInput in;
  in.pose = poses;
  in.betas = betas.expand({T, 10});
  in.transl = transl;
  at::Tensor verts = model().forward(in).vertices;
  at::Tensor faces = model().faces();
  at::Tensor colors = torch::full({faces.size(0), 3}, 0.5, torch::kFloat);
  const std::string dir = smplcap::testing::temp_dir("overlay");
  for (int64_t k = 0; k < T; ++k) {
    at::Tensor vc = torch::matmul(verts[k] - C, R.t());
    render::PinholeCamera pc{500, 500, 160, 120};
    at::Tensor gt_mask = render::render_mesh(torch::zeros({240, 320, 3}, torch::kUInt8), vc, faces, colors, pc).face_index >= 0;
    mocap::OverlayFrame of = mocap::render_overlay_frame(model(), r, k, {});
    const double inter = (of.mask & gt_mask).sum().item<double>(), uni = (of.mask | gt_mask).sum().item<double>();
    std::printf("overlay frame %lld: silhouette IoU %.3f (%g px)\n", static_cast<long long>(k), inter / uni, uni);
    EXPECT_GT(inter / uni, 0.85);
  }
  // The video writer: MP4 (or the MJPG fallback) with PNG frames on request.
  const std::string out = mocap::write_overlay_video(model(), r, "", dir + "/overlay.mp4",
                                                     mocap::OverlayOptions().png_dir(dir + "/frames"));
  EXPECT_TRUE(fs::exists(out));
  EXPECT_GT(fs::file_size(out), 1000u);
  EXPECT_TRUE(fs::exists(dir + "/frames/frame_000000.png"));
}
