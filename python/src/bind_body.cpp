// SPDX-License-Identifier: BSD-3-Clause
// smplcap.SMPL with smplx's names: body = smplcap.SMPL(path); out = body(betas=..., body_pose=...).
#include <torch/types.h>

#include "bind.h"
#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/body/lbs.h"
#include "smplcap/body/model_data.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"

namespace smplcap::python {
namespace {

c10::ScalarType parse_dtype(const py::object& o) {
  std::string s = py::str(o);
  if (s == "torch.float32" || s == "float32" || s == "float" || s == "torch.float") return c10::kFloat;
  if (s == "torch.float64" || s == "float64" || s == "double" || s == "torch.double") return c10::kDouble;
  throw ConfigError(smplcap::str("dtype must be torch.float32 or torch.float64, got ", s));
}

c10::Device parse_device(const py::object& o) { return c10::Device(std::string(py::str(o))); }

body::SMPLInput make_input(const py::object& betas, const py::object& body_pose, const py::object& global_orient,
                           const py::object& transl, const py::object& pose) {
  body::SMPLInput in;
  in.betas = to_tensor(betas, "betas");
  in.body_pose = to_tensor(body_pose, "body_pose");
  in.global_orient = to_tensor(global_orient, "global_orient");
  in.transl = to_tensor(transl, "transl");
  in.pose = to_tensor(pose, "pose");
  return in;
}

}  // namespace

void bind_body(py::module_& m) {
  py::class_<body::SMPLOutput>(m, "SMPLOutput", "Outputs of SMPL.forward; fields not computed are None.")
      .def_readonly("vertices", &body::SMPLOutput::vertices, "[B, N, 3] posed mesh")
      .def_readonly("joints", &body::SMPLOutput::joints, "[B, 24, 3] posed SMPL joints")
      .def_readonly("keypoints", &body::SMPLOutput::keypoints, "[B, 19, 3] LSP-14 + 5 face keypoints")
      .def_readonly("transforms", &body::SMPLOutput::transforms, "[B, 24, 4, 4] global joint transforms")
      .def_readonly("rot_mats", &body::SMPLOutput::rot_mats, "[B, 24, 3, 3] local joint rotations")
      .def_readonly("full_pose", &body::SMPLOutput::full_pose, "[B, 24, 3, 3] (same as rot_mats)")
      .def_readonly("betas", &body::SMPLOutput::betas, "[B, S] betas used (zero-padded)")
      .def("__repr__", [](const body::SMPLOutput& o) {
        return smplcap::str("SMPLOutput(vertices=", o.vertices.defined() ? smplcap::str(o.vertices.sizes()) : "None",
                   ", joints=", o.joints.sizes(), ", keypoints=",
                   o.keypoints.defined() ? smplcap::str(o.keypoints.sizes()) : "None", ")");
      });

  // SMPL.forward and SMPL.__call__: one function (smplx's calling convention).
  const auto forward = [](const body::SMPL& b, py::object betas, py::object body_pose, py::object global_orient,
                          py::object transl, py::object pose, bool return_verts, bool return_keypoints) {
    auto in = make_input(betas, body_pose, global_orient, transl, pose);
    body::SMPLOutputOptions what;
    what.vertices(return_verts);
    what.keypoints(return_keypoints);
    py::gil_scoped_release nogil;
    return b.forward(in, what);
  };
  py::class_<body::SMPL>(m, "SMPL", R"doc(The SMPL body model (smplx's lbs computation).

    body = smplcap.SMPL("SMPL_NEUTRAL.pkl")          # .pkl, .npz or .h5
    out = body(betas=b, body_pose=p, global_orient=g, transl=t)
    out.vertices  # [B, N, 3]; out.joints [B, 24, 3]; out.keypoints [B, 19, 3]

Inputs may be torch tensors (autograd flows) or numpy arrays; omitted inputs are zeros.
)doc")
      .def(py::init([](const std::string& path, int64_t num_betas, py::object dtype, py::object device) {
             return body::load_body_model(path, num_betas, parse_dtype(dtype), parse_device(device));
           }),
           py::arg("model_path"), py::arg("num_betas") = 10, py::arg("dtype") = "float32",
           py::arg("device") = "cpu",
           "Loads a model file, or the built-in model for 'synthetic' (the one resolution of model names the CLI\n"
           "uses too); num_betas <= 0 keeps all shape directions.")
      .def_static(
          "_from_arrays",
          [](const at::Tensor& v_template, const at::Tensor& shapedirs, const at::Tensor& posedirs,
             const at::Tensor& J_regressor, const at::Tensor& lbs_weights, const at::Tensor& faces,
             const std::vector<int64_t>& parents, py::object keypoint_regressor, const std::string& source) {
            // The torch.nn.Module wrapper's buffers (smplx layout) back to the file layout; the
            // model is then rebuilt on their device and dtype (precomputation in float64).
            body::ModelData d;
            const int64_t N = v_template.size(0), J = lbs_weights.size(1);
            SMPLCAP_CHECK(posedirs.dim() == 2 && posedirs.size(1) == 3 * N, ConfigError,
                          "SMPL buffer 'posedirs' must be [P, 3N] with N = ", N, ", got ", posedirs.sizes());
            SMPLCAP_CHECK(int64_t(parents.size()) == J, ConfigError, "SMPL: ", parents.size(),
                          " parents for ", J, " joints");
            d.v_template = v_template.detach();
            d.shapedirs = shapedirs.detach();
            d.posedirs = posedirs.detach().t().reshape({N, 3, posedirs.size(0)});
            d.J_regressor = J_regressor.detach();
            d.weights = lbs_weights.detach();
            d.faces = faces.detach();
            auto kt = torch::empty({2, J}, torch::kLong);
            for (int64_t j = 0; j < J; ++j) {
              kt[0][j] = parents[j];
              kt[1][j] = j;
            }
            d.kintree_table = kt;
            if (!keypoint_regressor.is_none()) d.cocoplus_regressor = to_tensor(keypoint_regressor, "keypoint_regressor").detach();
            d.source = source;
            const auto dtype = v_template.scalar_type();
            SMPLCAP_CHECK(dtype == c10::kFloat || dtype == c10::kDouble, ConfigError,
                          "SMPL buffers must be float32 or float64, got ", dtype);
            // Validation and precomputation on the CPU in float64, then one conversion.
            for (at::Tensor* t : {&d.v_template, &d.shapedirs, &d.posedirs, &d.J_regressor, &d.weights, &d.cocoplus_regressor})
              if (t->defined()) *t = t->to(c10::kCPU, c10::kDouble);
            d.faces = d.faces.to(c10::kCPU, c10::kLong);
            py::gil_scoped_release nogil;
            return body::SMPL(d, shapedirs.size(2), dtype, v_template.device());
          },
          py::arg("v_template"), py::arg("shapedirs"), py::arg("posedirs"), py::arg("J_regressor"),
          py::arg("lbs_weights"), py::arg("faces"), py::arg("parents"), py::arg("keypoint_regressor"),
          py::arg("source") = "")
      .def_property_readonly("has_keypoint_regressor_from_file", &body::SMPL::has_keypoint_regressor_from_file)
      .def(
          "forward", forward,
          py::arg("betas") = py::none(), py::arg("body_pose") = py::none(), py::arg("global_orient") = py::none(),
          py::arg("transl") = py::none(), py::arg("pose") = py::none(), py::arg("return_verts") = true,
          py::arg("return_keypoints") = true,
          "betas [B,S'<=S], body_pose [B,69]/[B,23,3]/[B,23,3,3], global_orient [B,3]/[B,1,3,3], transl [B,3]; "
          "or pose [B,72]/[B,24,3]/[B,24,3,3] instead of body_pose+global_orient.")
      .def(
          "__call__", forward,
          py::arg("betas") = py::none(), py::arg("body_pose") = py::none(), py::arg("global_orient") = py::none(),
          py::arg("transl") = py::none(), py::arg("pose") = py::none(), py::arg("return_verts") = true,
          py::arg("return_keypoints") = true)
      .def(
          "forward_joints",
          [](const body::SMPL& b, py::object betas, py::object body_pose, py::object global_orient,
             py::object transl, py::object pose) {
            auto in = make_input(betas, body_pose, global_orient, transl, pose);
            py::gil_scoped_release nogil;
            return b.forward_joints(in);
          },
          py::arg("betas") = py::none(), py::arg("body_pose") = py::none(), py::arg("global_orient") = py::none(),
          py::arg("transl") = py::none(), py::arg("pose") = py::none(),
          "Joints-only path: joints, keypoints and transforms without skinning the whole mesh.")
      .def(
          "height", [](const body::SMPL& b, py::object betas) { return b.height(to_tensor(betas, "betas")); },
          py::arg("betas"), "f_h(beta): rest-pose vertical extent of the shaped template, metres. [B,S'] -> [B]")
      .def(
          "to",
          [](const body::SMPL& b, py::object device, py::object dtype) {
            return b.to(device.is_none() ? b.device() : parse_device(device),
                        dtype.is_none() ? b.dtype() : parse_dtype(dtype));
          },
          py::arg("device") = py::none(), py::arg("dtype") = py::none())
      .def_property_readonly("faces", &body::SMPL::faces, "[F, 3] int64 triangle indices")
      .def_property_readonly("parents", &body::SMPL::parents, "kinematic tree parents (root -1)")
      .def_property_readonly("num_vertices", &body::SMPL::num_vertices)
      .def_property_readonly("num_joints", &body::SMPL::num_joints)
      .def_property_readonly("num_betas", &body::SMPL::num_betas)
      .def_property_readonly("v_template", &body::SMPL::v_template)
      .def_property_readonly("shapedirs", &body::SMPL::shapedirs)
      .def_property_readonly("posedirs", &body::SMPL::posedirs, "[9(J-1), 3N] (smplx layout)")
      .def_property_readonly("J_regressor", &body::SMPL::J_regressor)
      .def_property_readonly("lbs_weights", &body::SMPL::lbs_weights)
      .def_property_readonly("keypoint_regressor", &body::SMPL::keypoint_regressor)
      .def_property_readonly("dtype", [](const body::SMPL& b) {
        return py::module_::import("torch").attr(b.dtype() == c10::kDouble ? "float64" : "float32");
      })
      .def_property_readonly("device", [](const body::SMPL& b) { return b.device().str(); })
      .def_property_readonly("source", [](const body::SMPL& b) { return fs_str(b.source()); })
      .def_property_readonly(
          "hash", [](const body::SMPL& b) { return b.hash(); },
          "SHA-256 (64 hex digits) of the model's arrays (body::SMPL::hash(): v_template, shapedirs[:, :, :10],\n"
          "posedirs, J_regressor, lbs_weights as float32, faces and parents as int64, keypoint_regressor as\n"
          "float32); capture results store it as model_hash and their consumers compare it.")
      .def("__repr__", [](const body::SMPL& b) {
        return display_str(smplcap::str("SMPL(source='", b.source(), "', vertices=", b.num_vertices(), ", joints=",
                                        b.num_joints(), ", betas=", b.num_betas(), ")"));
      });

  m.def("convert_model", &body::convert_model, py::arg("src"), py::arg("dst"),
        "Converts a model file between .pkl, .npz and .h5 (format by extension).");
  m.def(
      "make_synthetic_model",
      [](const std::string& path, int64_t num_betas, uint64_t seed) {
        body::SyntheticModelOptions o;
        o.num_betas(num_betas);
        o.seed(seed);
        return fs_str(body::write_synthetic_model(path, o).front());
      },
      py::arg("path"), py::arg("num_betas") = 10, py::arg("seed") = 0,
      "Writes the deterministic synthetic SMPL-format model (not SMPL; for tests and demos) to `path` "
      "(.h5, .npz or .pkl with the official structure; a folder gets all three) and returns the (first) path.");
  // Forward kinematics of BVH skeletons (body/bvh_kinematics.h), on the dicts smplcap.io.read_bvh returns.
  auto bvh_fk = [&m](const char* name, at::Tensor (*f)(const io::Bvh&), const char* doc) {
    m.def(
        name,
        [f](const py::dict& bvh) {
          const io::Bvh b = bvh_from_dict(bvh);
          at::Tensor t;
          {
            py::gil_scoped_release release;
            t = f(b);
          }
          return py::cast(t).attr("numpy")();
        },
        py::arg("bvh"), doc);
  };
  bvh_fk("bvh_local_transforms", &body::bvh_local_transforms,
         "Local 4x4 transform of every joint of a BVH dict (smplcap.io.read_bvh) in every frame (F, J, 4, 4): "
         "T(offset + position channels) · R, R = product of the rotation channels in listed order (degrees).");
  bvh_fk("bvh_global_transforms", &body::bvh_global_transforms,
         "Global 4x4 transforms (F, J, 4, 4) of a BVH dict: global_j = global_parent(j) · local_j (file units).");
  bvh_fk("bvh_global_positions", &body::bvh_global_positions,
         "Forward kinematics of a BVH dict: global joint positions (F, J, 3) in file units.");
  bvh_fk("bvh_end_site_positions", &body::bvh_end_site_positions,
         "Global End Site positions (F, E, 3) of a BVH dict in file units, in the order of end_site_parents.");
  m.def("smpl_joint_names", &body::smpl_joint_names);
  m.def("keypoint_names", &body::keypoint_names);
  m.def("smpl_parents", &body::smpl_parents);
  // smplcap.lbs: body/lbs.h's building blocks.
  auto b = m.def_submodule("lbs", "smplx-style LBS building blocks (reference implementation).");
  b.def("blend_shapes", &body::blend_shapes, py::arg("coeffs"), py::arg("dirs"));
  b.def("vertices2joints", &body::vertices2joints, py::arg("J_regressor"), py::arg("vertices"));
  b.def("batch_rigid_transform", &body::batch_rigid_transform, py::arg("rot_mats"), py::arg("joints"),
        py::arg("parents"));
  b.def("lbs", &body::lbs, py::arg("betas"), py::arg("rot_mats"), py::arg("v_template"), py::arg("shapedirs"),
        py::arg("posedirs"), py::arg("J_regressor"), py::arg("parents"), py::arg("lbs_weights"));
}

}  // namespace smplcap::python
