// SPDX-License-Identifier: BSD-3-Clause
// smplcap._smplcap.data: dataset readers, preprocessing and the mixed loader (C++ smplcap::data).
#include <torch/types.h>

#include "bind.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/loader.h"
#include "smplcap/data/motions.h"
#include "smplcap/data/preprocess.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"

namespace smplcap::python {

namespace {
using namespace smplcap::data;

py::object to_numpy(const at::Tensor& t) {
  py::object torch_t = py::reinterpret_steal<py::object>(THPVariable_Wrap(t.contiguous().clone()));
  return torch_t.attr("numpy")();
}

py::dict annotation_dict(const Annotations& a, int64_t i) {
  Annotation s = a.at(i);
  py::dict d;
  d["image_path"] = s.image_path;
  d["dataset"] = a.dataset;
  d["keypoints2d"] = to_numpy(s.keypoints2d);
  d["center"] = py::make_tuple(s.center[0], s.center[1]);
  d["scale"] = s.scale;
  d["has_2d"] = s.has_2d;
  d["has_3d"] = s.has_3d;
  d["has_smpl"] = s.has_smpl;
  d["has_height"] = s.has_height;
  if (s.has_3d) d["keypoints3d"] = to_numpy(s.keypoints3d);
  if (s.has_smpl) {
    d["pose"] = to_numpy(s.pose);
    d["betas"] = to_numpy(s.betas);
  }
  if (s.has_height) d["height"] = s.height;
  if (s.intrinsics[0] > 0)
    d["intrinsics"] = py::make_tuple(s.intrinsics[0], s.intrinsics[1], s.intrinsics[2], s.intrinsics[3]);
  return d;
}

py::dict sample_dict(const Sample& s) {
  py::dict d;
  d["image"] = s.image;
  d["keypoints2d"] = s.keypoints2d;
  d["keypoints3d"] = s.keypoints3d;
  d["pose"] = s.pose;
  d["betas"] = s.betas;
  d["height"] = s.height;
  d["has_2d"] = s.has_2d;
  d["has_3d"] = s.has_3d;
  d["has_smpl"] = s.has_smpl;
  d["has_height"] = s.has_height;
  at::Tensor A = torch::tensor(std::vector<double>(s.transform.A.begin(), s.transform.A.end()), torch::kDouble);
  d["transform"] = A.view({2, 3});
  return d;
}

py::dict batch_dict(const Batch& b) {
  py::dict d;
  d["index"] = b.index;
  d["images"] = b.images;
  d["keypoints2d"] = b.keypoints2d;
  d["keypoints3d"] = b.keypoints3d;
  d["pose"] = b.pose;
  d["betas"] = b.betas;
  d["height"] = b.height;
  d["has_2d"] = b.has_2d;
  d["has_3d"] = b.has_3d;
  d["has_smpl"] = b.has_smpl;
  d["has_height"] = b.has_height;
  d["dataset"] = b.dataset;
  d["sample"] = b.sample;
  d["transforms"] = b.transforms;
  d["mocap_pose"] = b.mocap_pose;
  d["mocap_betas"] = b.mocap_betas;
  return d;
}

SampleOptions sample_options(int crop_size, bool augment, double scale_min, double scale_max, double translate_max,
                             double flip_probability, bool imagenet_normalize) {
  SampleOptions o;
  o.crop().crop_size(crop_size).imagenet_normalize(imagenet_normalize);
  o.augment(augment);
  o.scale_min(scale_min);
  o.scale_max(scale_max);
  o.translate_max(translate_max);
  o.flip_probability(flip_probability);
  return o;
}

ReaderOptions reader_options(bool check_images, bool skip_bad, const std::string& image_root) {
  ReaderOptions o;
  o.check_images(check_images);
  o.skip_bad(skip_bad);
  o.image_root(image_root);
  return o;
}
}  // namespace

void bind_data(py::module_& parent) {
  py::module_ m = parent.def_submodule("data", "Dataset readers, preprocessing and the mixed training loader.");

  m.attr("NUM_KEYPOINTS") = body::kNumKeypoints;
  m.def("keypoint_names", &body::keypoint_names, "Names of the 19 training keypoints (LSP-14 + 5 face).");
  m.def("flip_permutation", [] { auto p = body::keypoint_flip_permutation(); return std::vector<int>(p.begin(), p.end()); },
        "Left/right swap of the 19 keypoints for a horizontal flip.");
  m.def("joint_map_names", &body::joint_map_names);
  m.def("joint_map", [](const std::string& name) {
          const auto& j = body::joint_map(name);
          return std::vector<int>(j.index.begin(), j.index.end());
        }, py::arg("name"), "Source index of each of the 19 keypoints in set `name` (-1 = missing).");
  m.def("map_joints", [](const py::object& src, const std::string& name) {
          return body::map_joints(to_tensor(src, "source"), body::joint_map(name));
        }, py::arg("source"), py::arg("name"), "[..., J, C] → [..., 19, C] through the named joint map.");
  m.def("unmap_joints", [](const py::object& kp, const std::string& name) {
          return body::unmap_joints(to_tensor(kp, "keypoints"), body::joint_map(name));
        }, py::arg("keypoints"), py::arg("name"),
        "[..., 19, C] → [..., J, C] in the named set's order (map_joints' inverse; unmapped joints zero).");
  m.def(
      "make_synthetic_data",
      [](const py::object& model, const std::string& out_dir, const std::string& format, int64_t count, int sequences,
         uint64_t seed, int width, int height, double focal, double keypoint_noise, double keypoint_drop,
         double keypoint_swap, const std::string& motion, double camera_separation_deg, double camera_tilt_deg, bool floor,
         double subject_offset_x, double subject_offset_z, double subject_yaw_deg) {
        SyntheticDataOptions o;
        o.format(format).count(count).sequences(sequences).seed(seed);
        o.width(width).height(height).focal(focal);
        o.keypoint_noise(keypoint_noise).keypoint_drop(keypoint_drop).keypoint_swap(keypoint_swap);
        o.motion(motion).camera_separation_deg(camera_separation_deg).camera_tilt_deg(camera_tilt_deg);
        o.floor(floor).subject_offset_x(subject_offset_x).subject_offset_z(subject_offset_z);
        o.subject_yaw_deg(subject_yaw_deg);
        const body::SMPL& smpl = unwrap_native(model).cast<const body::SMPL&>();
        py::gil_scoped_release nogil;
        return make_synthetic_data(smpl, out_dir, o);
      },
      py::arg("model"), py::arg("out_dir"), py::arg("format") = "lsp", py::arg("count") = 100, py::arg("sequences") = 2,
      py::arg("seed") = 0, py::arg("width") = 320, py::arg("height") = 320, py::arg("focal") = 600.0,
      py::arg("keypoint_noise") = 0.0, py::arg("keypoint_drop") = 0.0, py::arg("keypoint_swap") = 0.0,
      py::arg("motion") = "random", py::arg("camera_separation_deg") = 40.0, py::arg("camera_tilt_deg") = 0.0,
      py::arg("floor") = false, py::arg("subject_offset_x") = 0.0, py::arg("subject_offset_z") = 0.0,
      py::arg("subject_yaw_deg") = 0.0,
      R"doc(Renders a synthetic set in a real dataset's format (the CLI's make-synthetic-data) with `model` (an
smplcap.SMPL) and returns the label file the readers take. format: lsp, lsp_ext, mpii, coco, h36m, mocap,
video or ipi; count: samples (frames per camera for video and ipi). video also writes OpenPose JSON per camera
(openpose_cam<c>/), with keypoint_noise (px), keypoint_drop (fraction of joints) and keypoint_swap (fraction
of frames with left/right swapped) to imitate a detector. ipi: motion ('random', 'arm_raise' or
'arm_raise_fast'), the cameras (camera_separation_deg, camera 1 pitched down by camera_tilt_deg), a tiled
floor, and the subject moved from the centre point (subject_offset_x along its left, subject_offset_z
towards camera 0, m) and turned (subject_yaw_deg) as in the paper's position and orientation tasks.)doc");
  m.def("flip_smpl_pose", [](const py::object& p) { return body::flip_smpl_pose(to_tensor(p, "pose")); }, py::arg("pose"),
        "Mirrors SMPL axis-angle poses [..., 72] for a horizontally flipped image.");

  py::class_<Annotations>(m, "Annotations", "All labels of one dataset in the common 19-keypoint form.")
      .def("__len__", &Annotations::size)
      .def("annotation", &annotation_dict, py::arg("i"),
           "The raw label of sample i in original image pixels: image_path, keypoints2d [19,3], "
           "keypoints3d [19,4], pose [72], betas [10], height, intrinsics (fx, fy, cx, cy) (where present) and "
           "has_* flags.")
      .def_readonly("dataset", &Annotations::dataset)
      .def_property_readonly("source", [](const Annotations& a) { return fs_str(a.source); })
      .def_property(
          "image_root", [](const Annotations& a) { return fs_str(a.image_root); },
          [](Annotations& a, const py::object& v) { a.image_root = path_arg(v, "image_root"); })
      .def_property_readonly("image_paths", [](const Annotations& a) { return fs_str_list(a.image_paths); })
      .def_readonly("keypoints2d", &Annotations::keypoints2d)
      .def_readonly("keypoints3d", &Annotations::keypoints3d)
      .def_readonly("pose", &Annotations::pose)
      .def_readonly("betas", &Annotations::betas)
      .def_readonly("height", &Annotations::height)
      .def_readonly("center", &Annotations::center)
      .def_readonly("scale", &Annotations::scale)
      .def_readonly("intrinsics", &Annotations::intrinsics)
      .def_readonly("has_2d", &Annotations::has_2d)
      .def_readonly("has_3d", &Annotations::has_3d)
      .def_readonly("has_smpl", &Annotations::has_smpl)
      .def_readonly("has_height", &Annotations::has_height)
      .def_readonly("skipped", &Annotations::skipped)
      .def("__repr__", [](const Annotations& a) {
        return display_str("<smplcap.data.Annotations " + a.dataset + " n=" + std::to_string(a.size()) + " from " + a.source + ">");
      });

  py::class_<MocapSet>(m, "MocapSet", "SMPL parameter samples for the discriminators.")
      .def("__len__", &MocapSet::size)
      .def_property_readonly("source", [](const MocapSet& m) { return fs_str(m.source); })
      .def_readonly("pose", &MocapSet::pose)
      .def_readonly("betas", &MocapSet::betas);

  auto reader = [&m](const char* name, Annotations (*fn)(const std::string&, const ReaderOptions&), const char* doc) {
    m.def(name, [fn](const std::string& path, bool check_images, bool skip_bad, const std::string& image_root) {
            return fn(path, reader_options(check_images, skip_bad, image_root));
          }, py::arg("path"), py::arg("check_images") = false, py::arg("skip_bad") = false,
          py::arg("image_root") = "", doc);
  };
  reader("read_lsp", &read_lsp, "LSP / LSP-extended joints.mat (file or folder).");
  reader("read_mpii_h5", &read_mpii_h5, "MPII stacked-hourglass annot/*.h5.");
  reader("read_h36m", &read_h36m, "Human3.6M HMR/SPIN-style HDF5 (or SPIN .npz).");
  m.def("read_mpii_mat", [](const std::string& p, bool c, bool s, const std::string& r, bool include_test) {
          return read_mpii_mat(p, reader_options(c, s, r), include_test);
        }, py::arg("path"), py::arg("check_images") = false, py::arg("skip_bad") = false, py::arg("image_root") = "",
        py::arg("include_test") = false, "MPII official release .mat.");
  m.def("read_coco", [](const std::string& p, bool c, bool s, const std::string& r, int min_keypoints) {
          return read_coco(p, reader_options(c, s, r), min_keypoints);
        }, py::arg("path"), py::arg("check_images") = false, py::arg("skip_bad") = false, py::arg("image_root") = "",
        py::arg("min_keypoints") = 0, "COCO person keypoints JSON.");
  m.def("read_spin_npz", [](const std::string& p, bool c, bool s, const std::string& r, const std::string& ds) {
          return read_spin_npz(p, reader_options(c, s, r), ds);
        }, py::arg("path"), py::arg("check_images") = false, py::arg("skip_bad") = false, py::arg("image_root") = "",
        py::arg("dataset") = "", "SPIN-style preprocessed .npz (any dataset).");
  m.def("read_mpi_inf_3dhp", [](const std::string& p, bool c, bool s, const std::string& r, int step, bool calib) {
          return read_mpi_inf_3dhp(p, reader_options(c, s, r), step, calib);
        }, py::arg("path"), py::arg("check_images") = false, py::arg("skip_bad") = false, py::arg("image_root") = "",
        py::arg("frame_step") = 10, py::arg("require_calibration") = false,
        "MPI-INF-3DHP annot.mat (28 joints); intrinsics from camera.calibration beside it (IoError when missing "
        "and require_calibration).");
  m.def("read_mpi_inf_3dhp_calibration", [](const std::string& p) {
          py::list out;
          auto mat4 = [](const std::array<double, 16>& v) {
            return torch::tensor(std::vector<double>(v.begin(), v.end()), torch::kDouble).view({4, 4});
          };
          for (const auto& c : read_mpi_inf_3dhp_calibration(p)) {
            py::dict d;
            d["name"] = c.name;
            d["size"] = py::make_tuple(c.width, c.height);
            d["intrinsic"] = mat4(c.intrinsic);
            d["extrinsic"] = mat4(c.extrinsic);
            out.append(d);
          }
          return out;
        }, py::arg("path"), "MPI-INF-3DHP camera.calibration: one dict per camera (name, size, intrinsic 4x4, "
        "extrinsic 4x4 with translation in mm).");
  m.def("read_ipi", [](const std::string& p, bool c, bool s, const std::string& r, int step, double unit) {
          return read_ipi(p, reader_options(c, s, r), step, unit);
        }, py::arg("path"), py::arg("check_images") = false, py::arg("skip_bad") = false, py::arg("image_root") = "",
        py::arg("frame_step") = 1, py::arg("bvh_unit") = 0.01,
        "iPi-style set (root of sequence folders, or one sequence): motion.bvh + subject.json + frames/<camera>/. "
        "bvh_unit: metres per BVH unit (0.01 = cm).");
  m.def("read_annotations", [](const std::string& p, const std::string& f, bool c, bool s, const std::string& r) {
          return read_annotations(p, f, reader_options(c, s, r));
        }, py::arg("path"), py::arg("format") = "auto", py::arg("check_images") = false, py::arg("skip_bad") = false,
        py::arg("image_root") = "", "Any supported annotation file, format by extension/keys.");
  m.def("read_mocap", &read_mocap, py::arg("path"), "Mocap SMPL parameters (HDF5 / npz with poses, betas).");
  // Training-pose sets from motion capture (data/motions.h): a dict of the file's keys, widened.
  m.def(
      "read_pose_set",
      [](const std::string& path) {
        const PoseSet s = read_pose_set(path);
        py::dict d;
        d["poses"] = s.poses, d["betas"] = s.betas, d["clip"] = s.clip, d["frame"] = s.frame;
        d["clips"] = s.clips, d["kind"] = s.kind, d["kinds"] = s.kinds, d["joint_index"] = s.joint_index;
        d["joints"] = s.joints, d["residual_mm"] = s.residual_mm;
        return d;
      },
      py::arg("path"),
      "A training-pose set (.npz, data/motions.h): dict poses [N,72], betas [N,10], clip [N] (into clips), frame [N],\n"
      "clips, kind [N] (into kinds), kinds, joint_index [M] (SMPL joints), joints [N,M,3] (m, the fitted targets\n"
      "without the translation), residual_mm [N].");
  m.def(
      "write_pose_set",
      [](const py::dict& d, const std::string& path) {
        PoseSet s;
        auto t = [&](const char* k) {
          SMPLCAP_CHECK(d.contains(k), smplcap::ConfigError, "write_pose_set: the dict has no '", k, "'");
          return to_tensor(d[k], k);
        };
        auto v = [&](const char* k) {
          SMPLCAP_CHECK(d.contains(k), smplcap::ConfigError, "write_pose_set: the dict has no '", k, "'");
          return d[k].cast<std::vector<std::string>>();
        };
        s.poses = t("poses"), s.betas = t("betas"), s.clip = t("clip").to(torch::kLong), s.frame = t("frame").to(torch::kLong);
        s.clips = v("clips"), s.kind = t("kind").to(torch::kLong), s.kinds = v("kinds");
        s.joint_index = t("joint_index").to(torch::kLong), s.joints = t("joints"), s.residual_mm = t("residual_mm");
        write_pose_set(s, path);
      },
      py::arg("set"), py::arg("path"), "Writes a dict as read_pose_set returns it (float16 poses, betas, joints).");
  m.def(
      "fit_poses_to_joints",
      [](const py::object& model, const py::object& targets, const std::vector<int64_t>& smpl_joints, int64_t iterations,
         double lr, double pose_prior, double betas_prior, bool fit_betas, bool progress) {
        const body::SMPL& smpl = unwrap_native(model).cast<const body::SMPL&>();
        PoseFitOptions o;
        o.iterations(iterations).lr(lr).pose_prior(pose_prior).betas_prior(betas_prior).fit_betas(fit_betas).progress(progress);
        PoseFit f;
        {
          py::gil_scoped_release release;
          f = fit_poses_to_joints(smpl, to_tensor(targets, "targets"), smpl_joints, o);
        }
        py::dict d;
        d["poses"] = f.poses, d["betas"] = f.betas, d["transl"] = f.transl, d["joints"] = f.joints;
        d["residual_mm"] = f.residual_mm;
        return d;
      },
      py::arg("model"), py::arg("targets"), py::arg("smpl_joints"), py::arg("iterations") = 400, py::arg("lr") = 0.03,
      py::arg("pose_prior") = 1e-5, py::arg("betas_prior") = 1e-3, py::arg("fit_betas") = true, py::arg("progress") = false,
      "SMPL fitted to joint positions targets [N,M,3] (m), target m being SMPL joint smpl_joints[m] (data/motions.h):\n"
      "dict poses [N,72], betas [10] (one for the clip), transl [N,3], joints [N,M,3] (fitted), residual_mm [N].");
  m.def("write_lsp", &write_lsp, py::arg("ann"), py::arg("path"), py::arg("extended") = false);
  m.def("write_mpii_h5", &write_mpii_h5, py::arg("ann"), py::arg("path"));
  m.def("write_coco", &write_coco, py::arg("ann"), py::arg("path"), py::arg("image_sizes_wh") = std::vector<int>{});
  m.def("write_spin_npz", &write_spin_npz, py::arg("ann"), py::arg("path"));
  m.def("write_h36m_h5", &write_h36m_h5, py::arg("ann"), py::arg("path"));

  m.def("load_sample",
        [](const Annotations& a, int64_t i, int crop_size, bool augment, double smin, double smax, double tmax,
           double flip_p, bool imagenet, uint64_t seed, int64_t epoch) {
          SampleOptions o = sample_options(crop_size, augment, smin, smax, tmax, flip_p, imagenet);
          std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(i),
                            static_cast<uint32_t>(epoch)};
          std::mt19937_64 rng(seq);
          Sample s;
          {
            py::gil_scoped_release nogil;
            s = load_sample(a, i, o, rng);
          }
          return sample_dict(s);
        },
        py::arg("ann"), py::arg("i"), py::arg("crop_size") = 224, py::arg("augment") = false,
        py::arg("scale_min") = 0.8, py::arg("scale_max") = 1.25, py::arg("translate_max") = 20.0,
        py::arg("flip_probability") = 0.5, py::arg("imagenet_normalize") = true, py::arg("seed") = 0,
        py::arg("epoch") = 0,
        "Reads and preprocesses sample i (crop of SPEC.md §5, augmentation drawn from (seed, i, epoch)).");
  m.def("preprocess",
        [](const py::object& image, const Annotations& a, int64_t i, int crop_size, double scale, double tx, double ty,
           bool flip, bool imagenet) {
          SampleOptions o;
          o.crop().crop_size(crop_size).imagenet_normalize(imagenet);
          return sample_dict(preprocess(to_tensor(image, "image"), a.at(i), o, AugmentParams{scale, tx, ty, flip}));
        },
        py::arg("image"), py::arg("ann"), py::arg("i"), py::arg("crop_size") = 224, py::arg("scale") = 1.0,
        py::arg("tx") = 0.0, py::arg("ty") = 0.0, py::arg("flip") = false, py::arg("imagenet_normalize") = true,
        "Crops an [H,W,3] uint8 RGB image for sample i of `ann` with the given augmentation.");

  py::class_<MixedLoader>(m, "MixedLoader", "Batches mixed from several datasets plus mocap samples; threaded.")
      .def(py::init([](std::vector<Annotations> ds, std::vector<double> w, std::vector<MocapSet> mocap, int batch_size,
                       int mocap_factor, int num_workers, int prefetch, uint64_t seed, int crop_size, bool augment,
                       bool skip_bad) {
             LoaderOptions o;
             o.batch_size(batch_size);
             o.mocap_factor(mocap_factor);
             o.num_workers(num_workers);
             o.prefetch(prefetch);
             o.seed(seed);
             o.sample().crop().crop_size(crop_size);
             o.sample().augment(augment);
             o.skip_bad(skip_bad);
             return std::make_unique<MixedLoader>(std::move(ds), std::move(w), std::move(mocap), o);
           }),
           py::arg("datasets"), py::arg("weights") = std::vector<double>{}, py::arg("mocap") = std::vector<MocapSet>{},
           py::arg("batch_size") = 64, py::arg("mocap_factor") = 3, py::arg("num_workers") = 2, py::arg("prefetch") = 4,
           py::arg("seed") = 0, py::arg("crop_size") = 224, py::arg("augment") = true, py::arg("skip_bad") = false)
      .def("next", [](MixedLoader& l) {
             Batch b;
             {
               py::gil_scoped_release nogil;
               b = l.next();
             }
             return batch_dict(b);
           }, "The next batch of the stream.")
      .def("batch", [](const MixedLoader& l, int64_t b) {
             Batch out;
             {
               py::gil_scoped_release nogil;
               out = l.batch(b);
             }
             return batch_dict(out);
           }, py::arg("b"), "Batch b of the stream (a pure function of seed and b).")
      .def("reset", &MixedLoader::reset, py::arg("start") = 0)
      .def_property_readonly("weights", &MixedLoader::weights);
}

}  // namespace smplcap::python
