// mpmplan._core — the pybind11 bindings of libmpmplan. Every function is a thin call into the
// library (the same calls the `mpm` CLI makes, with the same checks and messages): no
// kinematics, dynamics or planning is computed here. Results that the CLI prints as JSON are
// built from the library's own JSON writers and wrapped as mpmplan.Record; batch versions loop
// over the rows of NumPy arrays. The package the user imports is python/mpmplan/__init__.py;
// docs/python.md is the reference.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mpm/control/simulation.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/io/task_yaml.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/planning/planner.hpp"
#include "mpm/trajectory/cycloid.hpp"
#include "args.hpp"
#include "records.hpp"

namespace py = pybind11;
using mpm::InputError;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
template <int R, int C>
using RowMajorMap = Eigen::Map<Eigen::Matrix<double, R, C, (C == 1 ? Eigen::ColMajor : Eigen::RowMajor)>>;

// ---- results as mpmplan.Record -------------------------------------------------------------

using mpm_python::int_arg;
using mpm_python::number_arg;
using mpm_python::path_arg;
using mpm_python::record_from_json;

py::object record_from_arrays(const py::dict& fields) {
  return py::module_::import("mpmplan._records").attr("Record")(fields);
}

py::object json_loads(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// ---- array arguments -----------------------------------------------------------------------

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// One argument of k numbers per row: shape (k,) (one row, broadcast against the others) or
// (n, k). `name` is the Python argument's name; messages name it like the CLI names its flags.
struct Rows {
  Array a;
  std::string name;
  int k = 0;
  py::ssize_t n = 1;
  bool single = true;

  const double* row(py::ssize_t i) const { return a.data() + (single ? 0 : i * k); }
  std::string row_name(py::ssize_t i) const { return single ? name : name + "[" + std::to_string(i) + "]"; }
  template <int K>
  Eigen::Matrix<double, K, 1> vec(py::ssize_t i) const {
    return Eigen::Map<const Eigen::Matrix<double, K, 1>>(row(i));
  }
};

Rows rows_arg(const py::object& obj, int k, const std::string& name) {
  Rows r;
  r.name = name;
  r.k = k;
  // Numbers only: forcecast alone would also read strings of digits and drop imaginary parts
  // (None, strings and other objects are dtype object or str).
  const py::array raw = py::array::ensure(obj);
  const char kind = raw ? raw.dtype().kind() : 'O';
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f') throw InputError(name, "expected an array of numbers");
  r.a = Array::ensure(raw);
  if (!r.a) throw InputError(name, "expected an array of numbers");
  if (r.a.ndim() == 1 && r.a.shape(0) == k) return r;
  if (r.a.ndim() == 2 && r.a.shape(1) == k) {
    r.single = false;
    r.n = r.a.shape(0);
    return r;
  }
  throw InputError(
      name, "expected shape (" + std::to_string(k) + ",) or (n, " + std::to_string(k) + "), got " + shape_text(r.a));
}

// A row argument that may be None (then `fallback`, e.g. zeros, for every row).
Rows rows_arg_or(const py::object& obj, int k, const std::string& name, const std::vector<double>& fallback) {
  if (obj.is_none()) return rows_arg(py::cast(fallback), k, name);
  return rows_arg(obj, k, name);
}

// The number of rows of a call: the batch arguments must agree; single ones broadcast.
py::ssize_t batch_size(std::initializer_list<const Rows*> args, bool& single) {
  single = true;
  py::ssize_t n = 1;
  const Rows* first = nullptr;
  for (const Rows* r : args) {
    if (r->single) continue;
    if (first && r->n != n)
      throw InputError(r->name,
                       "has " + std::to_string(r->n) + " rows but " + first->name + " has " + std::to_string(n));
    first = r;
    n = r->n;
    single = false;
  }
  return n;
}

// The CLI's check of numeric options (CLI11 accepts nan and inf): same input naming and reason.
void require_finite(const Rows& r, py::ssize_t i) {
  const double* v = r.row(i);
  for (int j = 0; j < r.k; ++j)
    if (!std::isfinite(v[j])) throw InputError(r.row_name(i) + "[" + std::to_string(j) + "]", "value must be finite");
}

// The CLI's --joints: finite, then inside the joint limits.
mpm::Vector5 joints_at(const mpm::Model& model, const Rows& r, py::ssize_t i) {
  require_finite(r, i);
  const mpm::Vector5 q = r.vec<5>(i);
  mpm::check_joint_limits(model, q, r.row_name(i));
  return q;
}

mpm::Vector5 finite5_at(const Rows& r, py::ssize_t i) {
  require_finite(r, i);
  return r.vec<5>(i);
}

mpm::BasePose base_at(const Rows& r, py::ssize_t i) {
  require_finite(r, i);
  const double* v = r.row(i);
  return {v[0], v[1], v[2]};
}

// An output of shape (n, dims...) for a batch, (dims...) for a single row.
Array out_array(bool single, py::ssize_t n, std::vector<py::ssize_t> dims) {
  if (!single) dims.insert(dims.begin(), n);
  return Array(dims);
}

template <int R, int C, class M>
void put(Array& a, py::ssize_t i, const M& m) {
  RowMajorMap<R, C>(a.mutable_data() + i * R * C) = m;
}

void put_scalar(Array& a, py::ssize_t i, double v) { a.mutable_data()[i] = v; }

// ---- model ---------------------------------------------------------------------------------

const char* const kModelDoc =
    "A robot: geometry, inertia, limits, friction, dynamics variant, gravity.\n\n"
    "Constants only; every function takes it as its first argument (Pinocchio style). Get one\n"
    "from default_model(), load_model(path) or model_from_yaml(text). The fields may be edited\n"
    "(e.g. model.inertia.m_p = 1.2 for a heavier platform); call model.validate() afterwards to\n"
    "check them with the robot-file rules.";

// A 5-vector field as a writable NumPy view into the model (def_readwrite would give a
// read-only one): model.limits.tau_max[2] = 4.0 edits the model.
template <class S, mpm::Vector5 S::*field>
py::cpp_function vector_view() {
  return py::cpp_function([](S& self) -> mpm::Vector5& { return self.*field; },
                          py::return_value_policy::reference_internal);
}
template <class S, mpm::Vector5 S::*field>
py::cpp_function vector_set() {
  return py::cpp_function([](S& self, const mpm::Vector5& v) { self.*field = v; });
}

void bind_model(py::module_& m) {
  py::class_<mpm::Geometry>(m, "Geometry", "Lengths of the robot (m); docs/kinematics.md has the frames.")
      .def_readwrite("a", &mpm::Geometry::a, "upper (parallelogram) link length")
      .def_readwrite("b", &mpm::Geometry::b, "lower (actuated) link length")
      .def_readwrite("e", &mpm::Geometry::e, "|B A_i|: base triangle radius")
      .def_readwrite("u", &mpm::Geometry::u, "|P C_i|: moving platform radius")
      .def_readwrite("d", &mpm::Geometry::d, "wheel track")
      .def_readwrite("h", &mpm::Geometry::h, "height of the Delta base B above the floor plane of M")
      .def_readwrite("r", &mpm::Geometry::r, "wheel radius")
      .def_readwrite("l_a", &mpm::Geometry::l_a, "cart mass centre A, behind M along -X_M")
      .def_readwrite("l_b", &mpm::Geometry::l_b, "Delta base B, behind M along -X_M");
  py::class_<mpm::Inertia>(m, "Inertia", "Mass model of thesis Ch. 5.1 (kg, kg m^2).")
      .def_readwrite("m_a", &mpm::Inertia::m_a, "each end mass of an upper link")
      .def_readwrite("m_b", &mpm::Inertia::m_b, "lower link (uniform rod)")
      .def_readwrite("m_p", &mpm::Inertia::m_p, "moving platform")
      .def_readwrite("m_c", &mpm::Inertia::m_c, "cart")
      .def_readwrite("I_p", &mpm::Inertia::I_p, "platform about the vertical")
      .def_readwrite("I_c", &mpm::Inertia::I_c, "cart about the vertical through A")
      .def_readwrite("I_f", &mpm::Inertia::I_f, "wheel + rotor about its axis");
  py::class_<mpm::Limits>(m, "Limits",
                          "Joint, rate and torque limits: 5-vectors in joint order [thL, thR, th1, th2, th3]\n"
                          "(NumPy views: model.limits.tau_max[2] = 4.0 edits the model), and the\n"
                          "planner's sampling-period bounds h_min, h_max (s).")
      .def_property("q_min", vector_view<mpm::Limits, &mpm::Limits::q_min>(),
                    vector_set<mpm::Limits, &mpm::Limits::q_min>(), "lower joint limits (rad)")
      .def_property("q_max", vector_view<mpm::Limits, &mpm::Limits::q_max>(),
                    vector_set<mpm::Limits, &mpm::Limits::q_max>(), "upper joint limits (rad)")
      .def_property("qd_max", vector_view<mpm::Limits, &mpm::Limits::qd_max>(),
                    vector_set<mpm::Limits, &mpm::Limits::qd_max>(), "rate limits (rad/s)")
      .def_property("qdd_max", vector_view<mpm::Limits, &mpm::Limits::qdd_max>(),
                    vector_set<mpm::Limits, &mpm::Limits::qdd_max>(), "acceleration limits (rad/s^2)")
      .def_property("qddd_max", vector_view<mpm::Limits, &mpm::Limits::qddd_max>(),
                    vector_set<mpm::Limits, &mpm::Limits::qddd_max>(), "jerk limits (rad/s^3)")
      .def_property("tau_min", vector_view<mpm::Limits, &mpm::Limits::tau_min>(),
                    vector_set<mpm::Limits, &mpm::Limits::tau_min>(), "lower torque limits (N m)")
      .def_property("tau_max", vector_view<mpm::Limits, &mpm::Limits::tau_max>(),
                    vector_set<mpm::Limits, &mpm::Limits::tau_max>(), "upper torque limits (N m)")
      .def_readwrite("h_min", &mpm::Limits::h_min, "smallest sampling period of the planner (s)")
      .def_readwrite("h_max", &mpm::Limits::h_max, "largest sampling period of the planner (s)");
  py::class_<mpm::Friction>(m, "Friction", "Joint friction f = viscous*qd + coulomb*tanh(qd/coulomb_velocity).")
      .def_property("viscous", vector_view<mpm::Friction, &mpm::Friction::viscous>(),
                    vector_set<mpm::Friction, &mpm::Friction::viscous>(), "viscous coefficients (N m s/rad), 5-vector")
      .def_property("coulomb", vector_view<mpm::Friction, &mpm::Friction::coulomb>(),
                    vector_set<mpm::Friction, &mpm::Friction::coulomb>(), "Coulomb torques (N m), 5-vector")
      .def_readwrite("coulomb_velocity", &mpm::Friction::coulomb_velocity, "smoothing velocity of the tanh (rad/s)");

  py::class_<mpm::Model>(m, "Model", kModelDoc)
      .def(py::init<const mpm::Model&>(), py::arg("other"), "A copy of another model.")
      .def("__copy__", [](const mpm::Model& self) { return mpm::Model(self); })
      .def(
          "__deepcopy__", [](const mpm::Model& self, const py::dict&) { return mpm::Model(self); }, py::arg("memo"))
      .def_readwrite("name", &mpm::Model::name, "Name of the robot (the robot file's `name`).")
      .def_readwrite("geometry", &mpm::Model::geometry, "Lengths (Geometry).")
      .def_readwrite("inertia", &mpm::Model::inertia, "Masses and inertias (Inertia).")
      .def_readwrite("limits", &mpm::Model::limits, "Limits (Limits).")
      .def_readwrite("friction", &mpm::Model::friction, "Joint friction (Friction).")
      .def_readwrite("gravity", &mpm::Model::gravity, "Gravity along -z (m/s^2).")
      .def_readwrite("singularity_tolerance", &mpm::Model::singularity_tolerance,
                     "Relative tolerance of the singularity classification.")
      .def_property(
          "dynamics", [](const mpm::Model& self) { return std::string(mpm::to_string(self.dynamics)); },
          [](mpm::Model& self, const std::string& v) {
            for (auto d :
                 {mpm::DynamicsVariant::coupled, mpm::DynamicsVariant::thesis, mpm::DynamicsVariant::thesis_simplified})
              if (v == mpm::to_string(d)) {
                self.dynamics = d;
                return;
              }
            throw InputError("dynamics", "expected coupled, thesis or thesis_simplified, got '" + v + "'");
          },
          "Dynamic model: 'coupled' (exact, default), 'thesis' or 'thesis_simplified' (docs/dynamics.md).")
      .def(
          "validate", [](const mpm::Model& self, const std::string& source) { mpm::validate_model(self, source); },
          py::arg("source") = "model",
          "Checks the fields with the robot-file rules; raises InputError naming `source` and the key.")
      .def(
          "to_yaml", [](const mpm::Model& self) { return mpm::model_to_yaml(self); },
          "The model as robot-file YAML (model_from_yaml reads it back to the same model).")
      .def(
          "to_dict", [](const mpm::Model& self) { return json_loads(mpm::model_to_json(self)); },
          "The resolved robot as a dict: exactly the object `mpm model --json` prints.")
      .def(
          "to_json", [](const mpm::Model& self) { return mpm::model_to_json(self).dump(2) + "\n"; },
          "The text `mpm model --json` prints for this robot.")
      .def("__repr__", [](const mpm::Model& self) { return "<mpmplan.Model '" + self.name + "'>"; });

  m.def(
      "load_model", [](const py::object& path) { return mpm::load_model(path_arg(path, "path")); }, py::arg("path"),
      "Reads a robot file (YAML, docs/robot-file.md). Raises InputError naming the file and key.");
  m.def("model_from_yaml", &mpm::model_from_yaml, py::arg("text"), py::arg("source") = "<string>",
        "Parses robot-file YAML text; `source` names it in error messages.");
  m.def(
      "default_model", []() { return mpm::default_model(); },
      "The embedded thesis robot (examples/robots/thesis.yaml, compiled in): what the CLI uses\n"
      "without --robot.");
  m.def("default_model_yaml", &mpm::default_model_yaml, "The exact YAML text of the embedded robot.");
  m.attr("joint_names") = py::make_tuple("thL", "thR", "th1", "th2", "th3");
}

// A Model may have been edited field by field: every call checks it with the robot-file rules,
// as the CLI's loader checks every robot it reads (InputError "model: inertia.m_p: ...").
void check_model(const mpm::Model& model) { mpm::validate_model(model, "model"); }

// ---- kinematics ----------------------------------------------------------------------------

py::object fk(const mpm::Model& model, const py::object& q_obj, const py::object& base_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q");
  const Rows base = rows_arg_or(base_obj, 3, "base", {0, 0, 0});
  bool single = true;
  const py::ssize_t n = batch_size({&q, &base}, single);
  mpm::Data data(model);
  if (single) {  // exactly `mpm fk --json`
    const mpm::Vector5 qv = joints_at(model, q, 0);
    const mpm::BasePose b = base_at(base, 0);
    const mpm::FkFailure f = mpm::kinematic_analysis(model, data, b, qv);
    if (f != mpm::FkFailure::none) throw InputError(q.name, mpm::to_string(f));
    // JSON writes inf (cond(J) at det A = 0) as null; the attributes keep the number itself.
    py::dict exact;
    exact["condition_number"] = data.condition_number;
    exact["manipulability"] = data.manipulability;
    exact["det_a"] = data.det_a;
    exact["det_b"] = data.det_b;
    return record_from_json(mpm::kinematics_to_json(data), exact);
  }
  Array platform = out_array(false, n, {3}), pose = out_array(false, n, {4}), jac = out_array(false, n, {4, 5}),
        jp = out_array(false, n, {3, 3}), det_a = out_array(false, n, {}), det_b = out_array(false, n, {}),
        cond = out_array(false, n, {}), manip = out_array(false, n, {}), null_space = out_array(false, n, {5});
  std::vector<std::string> sing(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const mpm::Vector5 qv = joints_at(model, q, i);
    const mpm::BasePose b = base_at(base, i);
    const mpm::FkFailure f = mpm::kinematic_analysis(model, data, b, qv);
    if (f != mpm::FkFailure::none) throw InputError(q.row_name(i), mpm::to_string(f));
    put<3, 1>(platform, i, data.platform);
    put<4, 1>(pose, i, data.pose);
    put<4, 5>(jac, i, data.J);
    put<3, 3>(jp, i, data.Jp);
    put_scalar(det_a, i, data.det_a);
    put_scalar(det_b, i, data.det_b);
    put_scalar(cond, i, data.condition_number);
    put_scalar(manip, i, data.manipulability);
    put<5, 1>(null_space, i, data.null_space);
    sing[i] = mpm::to_string(data.singularity);
  }
  py::dict d;
  d["platform"] = platform;
  d["pose"] = pose;
  d["jacobian"] = jac;
  d["jacobian_parallel"] = jp;
  d["det_a"] = det_a;
  d["det_b"] = det_b;
  d["singularity"] = py::module_::import("numpy").attr("array")(py::cast(sing));
  d["condition_number"] = cond;
  d["manipulability"] = manip;
  d["null_space"] = null_space;
  return record_from_arrays(d);
}

// The CLI's ik `reason`: "limb 2: out_of_reach", or the failure alone (assembly_mode).
std::string ik_reason(const mpm::DeltaIkResult& ik) {
  return ik.failed_limb >= 0 ? "limb " + std::to_string(ik.failed_limb + 1) + ": " + mpm::to_string(ik.failure)
                             : std::string(mpm::to_string(ik.failure));
}

py::object ik(const mpm::Model& model, const py::object& platform_obj, const py::object& pose_obj,
              const py::object& base_obj, bool check) {
  check_model(model);
  if (platform_obj.is_none() == pose_obj.is_none())
    throw InputError("ik", "give platform=[xp, yp, zp] or pose=[x, y, z] (with base=[xm, ym, phim])");
  if (!platform_obj.is_none() && !base_obj.is_none())
    throw InputError("base", "applies to pose=, not to platform= (a platform position is in frame B)");
  const bool world = !pose_obj.is_none();
  const Rows p = rows_arg(world ? pose_obj : platform_obj, 3, world ? "pose" : "platform");
  const Rows base = rows_arg_or(base_obj, 3, "base", {0, 0, 0});
  bool single = true;
  const py::ssize_t n = batch_size({&p, &base}, single);
  auto solve = [&](py::ssize_t i) {
    require_finite(p, i);
    const mpm::Vector3 x = p.vec<3>(i);
    const mpm::DeltaIkResult r =
        world ? mpm::inverse_kinematics_world(model, base_at(base, i), x) : mpm::delta_ik(model, x);
    if (check && !r.reachable) throw InputError(p.row_name(i), "unreachable (" + ik_reason(r) + ")");
    return r;
  };
  if (single) {  // the object `mpm ik --json` prints
    const mpm::DeltaIkResult r = solve(0);
    nlohmann::json j;
    if (world) {
      j["pose"] = mpm::json_vector(p.vec<3>(0));
      j["base"] = mpm::json_vector(base.vec<3>(0));
    } else {
      j["platform"] = mpm::json_vector(p.vec<3>(0));
    }
    j["reachable"] = r.reachable;
    j["delta"] = r.reachable ? mpm::json_vector(r.theta) : nlohmann::json();
    if (r.reachable) {
      nlohmann::json br = nlohmann::json::array();
      for (auto b : r.branch) br.push_back(b == mpm::LimbBranch::working ? "working" : "other");
      j["branch"] = br;
    } else {
      j["reason"] = ik_reason(r);
    }
    py::dict no_solution;  // JSON's null delta as a NaN 3-vector, like the batch form
    if (!r.reachable) {
      Array nan3(std::vector<py::ssize_t>{3});
      std::fill(nan3.mutable_data(), nan3.mutable_data() + 3, NAN);
      no_solution["delta"] = nan3;
    }
    return record_from_json(j, no_solution);
  }
  Array delta = out_array(false, n, {3});
  py::array_t<bool> reachable(n);
  std::vector<std::string> branch(3 * n), reason(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const mpm::DeltaIkResult r = solve(i);
    reachable.mutable_data()[i] = r.reachable;
    put<3, 1>(delta, i, r.reachable ? r.theta : mpm::Vector3::Constant(NAN));
    for (int l = 0; l < 3; ++l)
      branch[3 * i + l] = !r.reachable ? "" : r.branch[l] == mpm::LimbBranch::working ? "working" : "other";
    reason[i] = r.reachable ? "" : ik_reason(r);
  }
  py::object np = py::module_::import("numpy");
  py::dict d;
  if (world) {
    d["pose"] = p.a;
    d["base"] = base.single ? np.attr("broadcast_to")(base.a, py::make_tuple(n, 3)).attr("copy")() : py::object(base.a);
  } else {
    d["platform"] = p.a;
  }
  d["reachable"] = reachable;
  d["delta"] = delta;
  d["branch"] = np.attr("array")(py::cast(branch)).attr("reshape")(n, 3);
  d["reason"] = np.attr("array")(py::cast(reason));
  return record_from_arrays(d);
}

py::object jacobian_derivatives(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj,
                                const py::object& base_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q");
  const Rows qd = rows_arg_or(qd_obj, 5, "qd", {0, 0, 0, 0, 0});
  const Rows base = rows_arg_or(base_obj, 3, "base", {0, 0, 0});
  bool single = true;
  const py::ssize_t n = batch_size({&q, &qd, &base}, single);
  Array jac = out_array(single, n, {4, 5}), dj = out_array(single, n, {3, 4, 5}),
        dj_dphi = out_array(single, n, {4, 5}), djp = out_array(single, n, {3, 3, 3}),
        jdot = out_array(single, n, {4, 5});
  mpm::Data data(model);
  for (py::ssize_t i = 0; i < n; ++i) {
    const mpm::Vector5 qv = joints_at(model, q, i);
    const mpm::Vector5 qdv = finite5_at(qd, i);
    const mpm::BasePose b = base_at(base, i);
    const mpm::FkFailure f = mpm::forward_kinematics(model, data, b, qv);
    if (f != mpm::FkFailure::none) throw InputError(q.row_name(i), mpm::to_string(f));
    mpm::jacobian(model, data, b, qv);
    mpm::jacobian_derivatives(model, data, b, qv);
    put<4, 5>(jac, i, data.J);
    for (int k = 0; k < 3; ++k) {
      put<4, 5>(dj, 3 * i + k, data.dJ[k]);
      put<3, 3>(djp, 3 * i + k, data.dJp[k]);
    }
    put<4, 5>(dj_dphi, i, data.dJ_dphi);
    // phidot of the base from the wheel rates (the library's base kinematics).
    const double phidot = mpm::base_twist(model, qdv[0], qdv[1]).omega;
    put<4, 5>(jdot, i, mpm::jacobian_time_derivative(data, qdv, phidot));
  }
  py::dict d;
  d["jacobian"] = jac;
  d["dJ"] = dj;
  d["dJ_dphi"] = dj_dphi;
  d["dJp"] = djp;
  d["jacobian_dot"] = jdot;
  return record_from_arrays(d);
}

// ---- dynamics ------------------------------------------------------------------------------

const std::vector<double> kZero5{0, 0, 0, 0, 0};

// f() for row i of q. The library's dynamics name themselves when the Delta cannot be assembled
// ("dynamics: the Delta cannot be assembled at th = ..."): here the input is that row of q.
template <class F>
auto at_row(const Rows& q, py::ssize_t i, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    if (e.input() != "dynamics") throw;
    throw InputError(q.row_name(i), std::string(e.what()).substr(e.input().size() + 2));
  }
}

py::object dynamics(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj,
                    const py::object& qdd_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q");
  const Rows qd = rows_arg_or(qd_obj, 5, "qd", kZero5);
  const Rows qdd = rows_arg_or(qdd_obj, 5, "qdd", kZero5);
  bool single = true;
  const py::ssize_t n = batch_size({&q, &qd, &qdd}, single);
  mpm::DynamicsData dyn(model);
  if (single) {  // exactly `mpm dynamics --json`
    const mpm::Vector5 qv = joints_at(model, q, 0), qdv = finite5_at(qd, 0), qddv = finite5_at(qdd, 0);
    const mpm::Vector5 tau = at_row(q, 0, [&] { return mpm::inverse_dynamics(model, dyn, qv, qdv, qddv); });
    mpm::dynamics_terms(model, dyn, qv, qdv);
    return record_from_json(mpm::dynamics_to_json(model, dyn, qv, qdv, tau));
  }
  Array tau = out_array(false, n, {5}), mass = out_array(false, n, {5, 5}), grav = out_array(false, n, {5}),
        cor = out_array(false, n, {5}), fric = out_array(false, n, {5}), en = out_array(false, n, {}),
        kin = out_array(false, n, {}), pot = out_array(false, n, {});
  const bool has_energy = model.dynamics == mpm::DynamicsVariant::coupled;
  for (py::ssize_t i = 0; i < n; ++i) {
    const mpm::Vector5 qv = joints_at(model, q, i), qdv = finite5_at(qd, i), qddv = finite5_at(qdd, i);
    put<5, 1>(tau, i, at_row(q, i, [&] { return mpm::inverse_dynamics(model, dyn, qv, qdv, qddv); }));
    mpm::dynamics_terms(model, dyn, qv, qdv);
    put<5, 5>(mass, i, dyn.M);
    put<5, 1>(grav, i, dyn.gravity);
    put<5, 1>(cor, i, dyn.coriolis);
    put<5, 1>(fric, i, dyn.friction);
    const mpm::Energy e = has_energy ? mpm::energy(model, dyn, qv, qdv) : mpm::Energy{NAN, NAN};
    put_scalar(en, i, e.total());
    put_scalar(kin, i, e.kinetic);
    put_scalar(pot, i, e.potential);
  }
  py::dict d;
  d["model"] = py::str(mpm::to_string(model.dynamics));
  d["tau"] = tau;
  d["mass_matrix"] = mass;
  d["gravity"] = grav;
  d["coriolis"] = cor;
  d["friction"] = fric;
  d["energy"] = en;
  d["kinetic_energy"] = kin;
  d["potential_energy"] = pot;
  return record_from_arrays(d);
}

// Loops f(i, dyn) over the n rows of a call (of q), with one dynamics workspace.
template <class F>
void for_rows(const mpm::Model& model, const Rows& q, py::ssize_t n, F&& f) {
  mpm::DynamicsData dyn(model);
  for (py::ssize_t i = 0; i < n; ++i) at_row(q, i, [&] { f(i, dyn); });
}

Array inverse_dynamics(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj,
                       const py::object& qdd_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q"), qd = rows_arg_or(qd_obj, 5, "qd", kZero5),
             qdd = rows_arg_or(qdd_obj, 5, "qdd", kZero5);
  bool single;
  const py::ssize_t n = batch_size({&q, &qd, &qdd}, single);
  Array tau = out_array(single, n, {5});
  for_rows(model, q, n, [&](py::ssize_t i, mpm::DynamicsData& dyn) {
    put<5, 1>(tau, i, mpm::inverse_dynamics(model, dyn, joints_at(model, q, i), finite5_at(qd, i), finite5_at(qdd, i)));
  });
  return tau;
}

Array forward_dynamics(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj,
                       const py::object& tau_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q"), qd = rows_arg_or(qd_obj, 5, "qd", kZero5),
             tau = rows_arg_or(tau_obj, 5, "tau", kZero5);
  bool single;
  const py::ssize_t n = batch_size({&q, &qd, &tau}, single);
  Array qdd = out_array(single, n, {5});
  for_rows(model, q, n, [&](py::ssize_t i, mpm::DynamicsData& dyn) {
    put<5, 1>(qdd, i, mpm::forward_dynamics(model, dyn, joints_at(model, q, i), finite5_at(qd, i), finite5_at(tau, i)));
  });
  return qdd;
}

Array mass_matrix(const mpm::Model& model, const py::object& q_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q");
  bool single;
  const py::ssize_t n = batch_size({&q}, single);
  Array out = out_array(single, n, {5, 5});
  for_rows(model, q, n, [&](py::ssize_t i, mpm::DynamicsData& dyn) {
    put<5, 5>(out, i, mpm::mass_matrix(model, dyn, joints_at(model, q, i)));
  });
  return out;
}

py::object energy(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj) {
  check_model(model);
  if (model.dynamics != mpm::DynamicsVariant::coupled)
    throw InputError("model", std::string("the ") + mpm::to_string(model.dynamics) +
                                  " dynamics have no consistent energy (use dynamics: coupled)");
  const Rows q = rows_arg(q_obj, 5, "q"), qd = rows_arg_or(qd_obj, 5, "qd", kZero5);
  bool single;
  const py::ssize_t n = batch_size({&q, &qd}, single);
  Array kin = out_array(single, n, {}), pot = out_array(single, n, {}), tot = out_array(single, n, {});
  for_rows(model, q, n, [&](py::ssize_t i, mpm::DynamicsData& dyn) {
    const mpm::Energy e = mpm::energy(model, dyn, joints_at(model, q, i), finite5_at(qd, i));
    put_scalar(kin, i, e.kinetic);
    put_scalar(pot, i, e.potential);
    put_scalar(tot, i, e.total());
  });
  py::dict d;
  d["kinetic"] = kin;
  d["potential"] = pot;
  d["total"] = tot;
  return record_from_arrays(d);
}

py::object inverse_dynamics_derivatives(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj,
                                        const py::object& qdd_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q"), qd = rows_arg_or(qd_obj, 5, "qd", kZero5),
             qdd = rows_arg_or(qdd_obj, 5, "qdd", kZero5);
  bool single;
  const py::ssize_t n = batch_size({&q, &qd, &qdd}, single);
  Array tau = out_array(single, n, {5}), ds = out_array(single, n, {5, 8}), dq = out_array(single, n, {5, 5}),
        dqd = out_array(single, n, {5, 5}), dqdd = out_array(single, n, {5, 5});
  for_rows(model, q, n, [&](py::ssize_t i, mpm::DynamicsData& dyn) {
    mpm::inverse_dynamics_derivatives(model, dyn, joints_at(model, q, i), finite5_at(qd, i), finite5_at(qdd, i));
    put<5, 1>(tau, i, dyn.tau);
    put<5, 8>(ds, i, dyn.dtau_ds);
    // s = (x_m, y_m, phi_m, thL, thR, th1, th2, th3): its last five columns are d tau / d q.
    put<5, 5>(dq, i, dyn.dtau_ds.rightCols<5>());
    put<5, 5>(dqd, i, dyn.dtau_dqd);
    put<5, 5>(dqdd, i, dyn.dtau_dqdd);
  });
  py::dict d;
  d["tau"] = tau;
  d["dtau_ds"] = ds;
  d["dtau_dq"] = dq;
  d["dtau_dqd"] = dqd;
  d["dtau_dqdd"] = dqdd;
  return record_from_arrays(d);
}

py::object forward_dynamics_derivatives(const mpm::Model& model, const py::object& q_obj, const py::object& qd_obj,
                                        const py::object& tau_obj) {
  check_model(model);
  const Rows q = rows_arg(q_obj, 5, "q"), qd = rows_arg_or(qd_obj, 5, "qd", kZero5),
             tau = rows_arg_or(tau_obj, 5, "tau", kZero5);
  bool single;
  const py::ssize_t n = batch_size({&q, &qd, &tau}, single);
  Array qdd = out_array(single, n, {5}), dq = out_array(single, n, {5, 5}), dqd = out_array(single, n, {5, 5}),
        dtau = out_array(single, n, {5, 5});
  for_rows(model, q, n, [&](py::ssize_t i, mpm::DynamicsData& dyn) {
    const mpm::Vector5 qv = joints_at(model, q, i), qdv = finite5_at(qd, i), tauv = finite5_at(tau, i);
    const mpm::Vector5 a = mpm::forward_dynamics(model, dyn, qv, qdv, tauv);
    // Implicit differentiation of ID(q, qd, FD(q, qd, tau)) = tau: with the exact derivatives
    // of inverse dynamics at qdd = FD, d qdd = M^{-1} (d tau - dID/dq dq - dID/dqd dqd).
    mpm::inverse_dynamics_derivatives(model, dyn, qv, qdv, a);
    const Eigen::PartialPivLU<mpm::Matrix5> lu(dyn.dtau_dqdd);
    const mpm::Matrix5 m_inv = lu.inverse();
    put<5, 1>(qdd, i, a);
    put<5, 5>(dq, i, -m_inv * dyn.dtau_ds.rightCols<5>());
    put<5, 5>(dqd, i, -m_inv * dyn.dtau_dqd);
    put<5, 5>(dtau, i, m_inv);
  });
  py::dict d;
  d["qdd"] = qdd;
  d["dqdd_dq"] = dq;
  d["dqdd_dqd"] = dqd;
  d["dqdd_dtau"] = dtau;
  return record_from_arrays(d);
}

// ---- cycloidal profile ---------------------------------------------------------------------

mpm::CycloidProfile cycloid(const mpm::Model& model, const py::object& from_obj, const py::object& to_obj) {
  check_model(model);
  const Rows a = rows_arg(from_obj, 5, "q_from"), b = rows_arg(to_obj, 5, "q_to");
  if (!a.single) throw InputError("q_from", "expected shape (5,), got " + shape_text(a.a));
  if (!b.single) throw InputError("q_to", "expected shape (5,), got " + shape_text(b.a));
  require_finite(a, 0);
  require_finite(b, 0);
  return mpm::cycloid_min_time(model, a.vec<5>(0), b.vec<5>(0), "q_from", "q_to");
}

void bind_cycloid(py::module_& m) {
  py::class_<mpm::CycloidProfile>(m, "CycloidProfile",
                                  "Minimum-time synchronised cycloidal profile (thesis Ch. 4.1): from cycloid().")
      .def_readonly("q_start", &mpm::CycloidProfile::q_start, "start configuration (rad)")
      .def_readonly("q_goal", &mpm::CycloidProfile::q_goal, "goal configuration (rad)")
      .def_readonly("duration", &mpm::CycloidProfile::duration, "T = max_j T_j (s)")
      .def_readonly("per_joint", &mpm::CycloidProfile::per_joint, "T_j of each joint alone (s)")
      .def_property_readonly(
          "binding_joint",
          [](const mpm::CycloidProfile& p) {
            return std::string(p.binding_joint >= 0 ? mpm::kJointNames[p.binding_joint] : "none");
          },
          "the joint whose limit sets T ('none' when start == goal)")
      .def_property_readonly(
          "binding_limit", [](const mpm::CycloidProfile& p) { return std::string(mpm::to_string(p.binding_limit)); },
          "which of its limits: 'velocity', 'acceleration', 'jerk' (or 'none')")
      .def(
          "state",
          [](const mpm::CycloidProfile& p, const py::object& t_obj) {
            const Array t = Array::ensure(t_obj);
            if (!t || t.ndim() > 1) throw InputError("t", "expected a number or a 1-D array of times");
            const bool single = t.ndim() == 0;
            const py::ssize_t n = single ? 1 : t.shape(0);
            Array q = out_array(single, n, {5}), qd = out_array(single, n, {5}), qdd = out_array(single, n, {5}),
                  qddd = out_array(single, n, {5});
            for (py::ssize_t i = 0; i < n; ++i) {
              if (!std::isfinite(t.data()[i]))
                throw InputError(single ? "t" : "t[" + std::to_string(i) + "]", "value must be finite");
              const mpm::CycloidState s = mpm::cycloid_state(p, t.data()[i]);
              put<5, 1>(q, i, s.q);
              put<5, 1>(qd, i, s.qd);
              put<5, 1>(qdd, i, s.qdd);
              put<5, 1>(qddd, i, s.qddd);
            }
            py::dict d;
            d["t"] = t;
            d["q"] = q;
            d["qd"] = qd;
            d["qdd"] = qdd;
            d["qddd"] = qddd;
            return record_from_arrays(d);
          },
          py::arg("t"),
          "State at time(s) t (clamped to [0, T]): Record with t, q, qd, qdd, qddd; shapes (5,) for a\n"
          "number, (n, 5) for n times.");

  m.def("cycloid", &cycloid, py::arg("model"), py::arg("q_from"), py::arg("q_to"),
        "The minimum-time cycloidal profile between two configurations (5-vectors inside the joint\n"
        "limits): every joint's rate, acceleration and jerk limits hold, the binding one exactly.");
  m.def(
      "profile",
      [](const mpm::Model& model, const py::object& from, const py::object& to, const py::object& samples) {
        const int n = static_cast<int>(int_arg(samples, "samples", 2, 1000000));
        const mpm::CycloidProfile p = cycloid(model, from, to);
        // The torques need the Delta assembled along the path: the ends named as the arguments
        // (as fk names q), a point between them as the path.
        mpm::Data data(model);
        for (const auto& [q, name] : {std::pair{p.q_start, "q_from"}, std::pair{p.q_goal, "q_to"}}) {
          const mpm::FkFailure f = mpm::forward_kinematics(model, data, mpm::BasePose{}, q);
          if (f != mpm::FkFailure::none) throw InputError(name, mpm::to_string(f));
        }
        try {
          return record_from_json(mpm::profile_to_json(p, mpm::profile_torques(model, p, n)));
        } catch (const InputError& e) {
          if (e.input() != "dynamics") throw;
          throw InputError("q_from -> q_to",
                           "the path leaves the workspace: " + std::string(e.what()).substr(e.input().size() + 2));
        }
      },
      py::arg("model"), py::arg("q_from"), py::arg("q_to"), py::arg("samples") = 81,
      "`mpm profile --json`: the profile with its torques at `samples` equally spaced times.\n"
      "Fields: duration, per_joint, binding, torque_feasible, max_abs_tau, clamped_samples,\n"
      "max_torque_excess, samples (a RecordList: samples.t, samples.q, samples.tau, ...).");
}

// ---- simulation ----------------------------------------------------------------------------

// The library names its options as the CLI's flags; here they are keyword arguments.
[[noreturn]] void rethrow_as_keyword(const InputError& e) {
  static const std::pair<const char*, const char*> kNames[] = {{"self-motion", "self_motion"},
                                                               {"joint-limit-gain", "joint_limit_gain"}};
  for (const auto& [lib, kw] : kNames)
    if (e.input() == lib) throw InputError(kw, std::string(e.what()).substr(e.input().size() + 2));
  throw e;
}

py::object simulate(const mpm::Model& model, const py::object& scenario_obj, const py::object& duration,
                    const py::object& dt, const py::object& kp, const py::object& kd, const py::object& self_motion,
                    const py::object& joint_limit_gain, const py::object& sample_every, const py::object& q_home,
                    const py::object& initial_error) {
  check_model(model);
  if (!py::isinstance<py::str>(scenario_obj))
    throw InputError("scenario", "expected line, parabola or hold, got '" + mpm_python::shown(scenario_obj) + "'");
  const std::string scenario = scenario_obj.cast<std::string>();
  mpm::SimulationOptions o;
  if (scenario == "line")
    o.scenario = mpm::Scenario::line;
  else if (scenario == "parabola")
    o.scenario = mpm::Scenario::parabola;
  else if (scenario == "hold")
    o.scenario = mpm::Scenario::hold;
  else
    throw InputError("scenario", "expected line, parabola or hold, got '" + scenario + "'");
  o.duration = number_arg(duration, "duration");
  o.dt = number_arg(dt, "dt");
  o.gains.kp = number_arg(kp, "kp");
  o.gains.kd = number_arg(kd, "kd");
  o.self_motion_rate = number_arg(self_motion, "self_motion");
  o.joint_limit_gain = number_arg(joint_limit_gain, "joint_limit_gain");
  o.sample_every = static_cast<int>(int_arg(sample_every, "sample_every", 1, std::numeric_limits<int>::max()));
  if (!q_home.is_none()) {
    const Rows r = rows_arg(q_home, 5, "q_home");
    if (!r.single) throw InputError("q_home", "expected shape (5,), got " + shape_text(r.a));
    o.q_home = joints_at(model, r, 0);
    mpm::Data data(model);  // named as fk names q (the simulation would name its first step)
    const mpm::FkFailure f = mpm::forward_kinematics(model, data, mpm::BasePose{}, o.q_home);
    if (f != mpm::FkFailure::none) throw InputError("q_home", mpm::to_string(f));
  }
  if (!initial_error.is_none()) {
    const Rows r = rows_arg(initial_error, 3, "initial_error");
    if (!r.single) throw InputError("initial_error", "expected shape (3,), got " + shape_text(r.a));
    require_finite(r, 0);
    o.initial_error = r.vec<3>(0);
  }
  mpm::SimulationResult res;
  try {
    py::gil_scoped_release release;
    res = mpm::simulate(model, o);
  } catch (const InputError& e) {
    rethrow_as_keyword(e);
  }
  return record_from_json(mpm::simulation_to_json(o, res));
}

// ---- planning ------------------------------------------------------------------------------

// The CLI's --N, as a keyword: an integer in [2, 2000] (the task file's bound).
int knots_arg(const py::object& obj) {
  return static_cast<int>(int_arg(obj, "N", 2, 2000, "an integer number of intervals"));
}

std::string solver_list() {
  std::string s;
  for (const char* n : mpm::planning::kSolverNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

// Task, robot and overrides resolved as the CLI does (SPEC §7): `robot` over the task's robot
// over the embedded default; then the task's limit overrides and validate_task.
struct Resolved {
  mpm::planning::Task task;
  mpm::Model model;
};

// The CLI's --time-limit, as a keyword: a positive, finite number of seconds.
double seconds_arg(const py::object& obj) {
  const double v = number_arg(obj, "time_limit");
  if (!std::isfinite(v) || !(v > 0))
    throw InputError("time_limit", "must be a positive number of seconds, got " + mpm_python::shown(obj));
  return v;
}

Resolved resolve(const py::object& task_obj, const py::object& robot, const py::object& solver, const py::object& N,
                 const py::object& time_limit, bool verbose) {
  Resolved r;
  const int n = N.is_none() ? 0 : knots_arg(N);
  const double seconds = time_limit.is_none() ? 0 : seconds_arg(time_limit);
  if (task_obj.is_none())
    r.task = mpm::planning::thesis_case(mpm::planning::ThesisCase::time_energy, n ? n : 50);
  else
    r.task = task_obj.cast<mpm::planning::Task>();
  if (n) r.task.N = n;
  if (!solver.is_none()) {
    const std::string s = py::str(solver);
    if (!mpm::planning::is_solver_name(s))
      throw InputError("solver", "unknown solver '" + s + "' (one of: " + solver_list() + ")");
    r.task.solver.solver = s;
  }
  if (seconds > 0) r.task.solver.time_limit = seconds;
  if (verbose) r.task.solver.verbose = true;
  mpm::Model base;
  if (py::isinstance<mpm::Model>(robot)) {
    base = robot.cast<mpm::Model>();
    mpm::validate_model(base, "robot");
  } else if (!robot.is_none()) {
    base = mpm::load_model(path_arg(robot, "robot"));
  } else {
    base = r.task.robot.empty() ? mpm::default_model() : mpm::load_model(r.task.robot);
  }
  r.model = mpm::planning::apply_limit_overrides(base, r.task);
  mpm::planning::validate_task(r.model, r.task);
  return r;
}

mpm::planning::PlanResult result_arg(const py::object& result) {
  // A Record from plan()/load_result(), or a dict of the same contract.
  py::object d = py::hasattr(result, "to_dict") ? result.attr("to_dict")() : result;
  std::string text;
  try {  // NaN and inf are not JSON (a Record writes them as null)
    text = py::module_::import("json").attr("dumps")(d, py::arg("allow_nan") = false).cast<std::string>();
  } catch (const py::error_already_set& e) {
    if (!e.matches(PyExc_ValueError) && !e.matches(PyExc_TypeError)) throw;
    throw InputError("result", std::string("not a plan result (a Record or a dict of JSON values): ") +
                                   (e.matches(PyExc_ValueError) ? std::string("it holds a NaN or an infinity")
                                                                : py::str(e.value()).cast<std::string>()));
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError("result", std::string("not a JSON object: ") + e.what());
  }
  return mpm::plan_result_from_json(j, "result");
}

const char* const kTaskArgDoc =
    "`task`: a Task (load_task, task_from_yaml, task_from_dict, thesis_case), or None for the\n"
    "thesis's case 3 (time and energy), as `mpm plan` without TASK. The package's plan()/pareto()\n"
    "also take a file path or a dict. `robot`: a Model or a robot-file path, over the task's\n"
    "`robot:` over the embedded default. `solver`, `N`, `time_limit`: override the task's (as\n"
    "--solver, --N, --time-limit).";

void bind_planning(py::module_& m) {
  py::class_<mpm::planning::Task>(m, "Task",
                                  "A planning task (docs/task-file.md): start, goal, via-points, weights, N,\n"
                                  "discretisation, limit overrides, solver options. From load_task(path),\n"
                                  "task_from_yaml(text), task_from_dict(d) or thesis_case(k).")
      .def(py::init<const mpm::planning::Task&>(), py::arg("other"), "A copy of another task.")
      .def("__copy__", [](const mpm::planning::Task& t) { return mpm::planning::Task(t); })
      .def(
          "__deepcopy__", [](const mpm::planning::Task& t, const py::dict&) { return mpm::planning::Task(t); },
          py::arg("memo"))
      .def_readwrite("name", &mpm::planning::Task::name, "name used in messages (the file name when loaded)")
      .def_readwrite("robot", &mpm::planning::Task::robot, "robot file named by the task ('' = embedded default)")
      .def_property(
          "N", [](const mpm::planning::Task& t) { return t.N; },
          [](mpm::planning::Task& t, const py::object& n) { t.N = knots_arg(n); }, "number of intervals (>= 2)")
      .def_property(
          "solver", [](const mpm::planning::Task& t) { return t.solver.solver; },
          [](mpm::planning::Task& t, const std::string& s) {
            if (!mpm::planning::is_solver_name(s))
              throw InputError("solver", "unknown solver '" + s + "' (one of: " + solver_list() + ")");
            t.solver.solver = s;
          },
          "solver name (mpmplan.solver_names)")
      .def_property_readonly(
          "discretisation",
          [](const mpm::planning::Task& t) { return std::string(mpm::planning::to_string(t.discretisation)); },
          "piecewise_linear | piecewise_constant | adams_bashforth")
      .def_property_readonly(
          "start_q", [](const mpm::planning::Task& t) { return t.start_q; }, "start configuration")
      .def("to_yaml", &mpm::task_to_yaml, "Every field as task-file YAML (task_from_yaml reads it back).")
      .def("__repr__", [](const mpm::planning::Task& t) { return "<mpmplan.Task '" + t.name + "'>"; });

  m.def(
      "load_task", [](const py::object& path) { return mpm::load_task(path_arg(path, "path")); }, py::arg("path"),
      "Reads a task file (docs/task-file.md) with the CLI's loader: the same checks and messages.\n"
      "A relative `robot:` path is resolved against the file's folder.");
  m.def("task_from_yaml", &mpm::task_from_yaml, py::arg("text"), py::arg("source") = "<string>",
        "Parses task-file YAML text; `source` names it in error messages. A relative `robot:` path\n"
        "is relative to the current folder.");
  m.def(
      "thesis_case",
      [](const py::object& case_obj, const py::object& N) {
        const bool ok = !py::isinstance<py::bool_>(case_obj) && PyIndex_Check(case_obj.ptr()) &&
                        case_obj >= py::int_(1) && case_obj <= py::int_(3);
        if (!ok) throw InputError("case", "expected 1, 2 or 3, got " + mpm_python::shown(case_obj));
        const int c = py::int_(case_obj).cast<int>();
        return mpm::planning::thesis_case(static_cast<mpm::planning::ThesisCase>(c), knots_arg(N));
      },
      py::arg("case"), py::arg("N") = 50,
      "The thesis's planning cases (Sec. 7.5): 1 minimum time, 2 minimum energy, 3 time and energy.");
  m.attr("solver_names") = [] {
    py::list l;
    for (const char* n : mpm::planning::kSolverNames) l.append(n);
    return py::tuple(l);
  }();

  m.def(
      "_plan",
      [](const py::object& task, const py::object& robot, const py::object& solver, const py::object& N,
         const py::object& time_limit, bool verbose) {
        const Resolved rs = resolve(task, robot, solver, N, time_limit, verbose);
        mpm::planning::PlanResult r;
        {
          py::gil_scoped_release release;
          r = mpm::planning::plan(rs.model, rs.task);
        }
        return record_from_json(mpm::plan_result_to_json(r));
      },
      py::arg("task"), py::arg("robot"), py::arg("solver"), py::arg("N"), py::arg("time_limit"), py::arg("verbose"),
      kTaskArgDoc);
  m.def(
      "_pareto",
      [](const py::object& task, const py::object& points_obj, const py::object& robot, const py::object& solver,
         const py::object& N, const py::object& time_limit) {
        const int points = static_cast<int>(int_arg(points_obj, "points", 2, 1000, "an integer number of points"));
        const Resolved rs = resolve(task, robot, solver, N, time_limit, false);
        std::vector<mpm::planning::ParetoPoint> front;
        {
          py::gil_scoped_release release;
          front = mpm::planning::pareto_front(rs.model, rs.task, points);
        }
        py::object rec = record_from_json(mpm::pareto_to_json(front));
        py::list plans;
        for (const auto& p : front) plans.append(record_from_json(mpm::plan_result_to_json(p.result)));
        return py::make_tuple(rec, plans);
      },
      py::arg("task"), py::arg("points"), py::arg("robot"), py::arg("solver"), py::arg("N"), py::arg("time_limit"),
      kTaskArgDoc);
  m.def(
      "_load_result",
      [](const py::object& path_obj) {
        const std::string path = path_arg(path_obj, "path");
        const std::string text = py::module_::import("mpmplan._records").attr("read_text")(path).cast<std::string>();
        nlohmann::json j;
        try {
          j = nlohmann::json::parse(text);
        } catch (const std::exception& e) {
          throw InputError(path, std::string("malformed JSON: ") + e.what());
        }
        if (!j.is_object()) throw InputError(path, "expected a JSON object (the result of mpm plan --json)");
        return record_from_json(mpm::plan_result_to_json(mpm::plan_result_from_json(j, path)));
      },
      py::arg("path"));
  m.def(
      "sample_plan",
      [](const py::object& result, const py::object& rate_obj, const py::object& model_obj) {
        const double rate = number_arg(rate_obj, "rate");
        if (!std::isfinite(rate) || !(rate > 0) || rate > 1e6)
          throw InputError("rate", "must be a sampling rate in (0, 1e6] Hz, got " + std::to_string(rate));
        if (!model_obj.is_none() && !py::isinstance<mpm::Model>(model_obj))
          throw py::type_error("model: expected a Model or None, not " +
                               std::string(py::str(model_obj.get_type().attr("__name__"))));
        const mpm::planning::PlanResult r = result_arg(result);
        if (r.knots.size() < 2) throw InputError("result", "has no trajectory (fewer than 2 knots)");
        // The reader keeps a non-finite number (JSON null) as NaN: no samples of such a trajectory.
        for (size_t k = 0; k < r.knots.size(); ++k) {
          const mpm::planning::Knot& kn = r.knots[k];
          const std::string where = "result: knots[" + std::to_string(k) + "]";
          if (!std::isfinite(kn.t) || !std::isfinite(kn.h)) throw InputError(where, "t and h must be finite");
          for (const auto& [v, name] :
               {std::pair<mpm::Vector5, const char*>{kn.q, "q"}, {kn.qd, "qd"}, {kn.qdd, "qdd"}, {kn.tau, "tau"}})
            for (int i = 0; i < 5; ++i)
              if (!std::isfinite(v[i]))
                throw InputError(where + "." + name + "[" + std::to_string(i) + "]", "value must be finite");
        }
        const mpm::Model model = model_obj.is_none() ? mpm::default_model() : model_obj.cast<mpm::Model>();
        check_model(model);
        const std::vector<mpm::planning::Knot> s = mpm::planning::sample_plan(model, r, rate);
        const py::ssize_t n = static_cast<py::ssize_t>(s.size());
        Array t = out_array(false, n, {}), h = out_array(false, n, {}), q = out_array(false, n, {5}),
              qd = out_array(false, n, {5}), qdd = out_array(false, n, {5}), tau = out_array(false, n, {5}),
              base = out_array(false, n, {3}), pose = out_array(false, n, {4});
        for (py::ssize_t i = 0; i < n; ++i) {
          put_scalar(t, i, s[i].t);
          put_scalar(h, i, s[i].h);
          put<5, 1>(q, i, s[i].q);
          put<5, 1>(qd, i, s[i].qd);
          put<5, 1>(qdd, i, s[i].qdd);
          put<5, 1>(tau, i, s[i].tau);
          put<3, 1>(base, i, mpm::Vector3(s[i].base.x, s[i].base.y, s[i].base.phi));
          put<4, 1>(pose, i, s[i].pose);
        }
        py::dict d;
        d["t"] = t;
        d["h"] = h;
        d["q"] = q;
        d["qd"] = qd;
        d["qdd"] = qdd;
        d["tau"] = tau;
        d["base"] = base;
        d["pose"] = pose;
        return record_from_arrays(d);
      },
      py::arg("result"), py::arg("rate") = 1000.0, py::arg("model") = py::none(),
      "Samples a plan result at `rate` Hz with the discretisation's exact interpolation (the rows of\n"
      "`mpm plan --out DIR`'s samples.csv): Record of arrays t (n,), h, q (n, 5), qd, qdd, tau,\n"
      "base (n, 3), pose (n, 4). `model`: the robot the plan was made for (default: embedded).");
}

const char* const kBatchNote =
    "\n\nBatch: every array argument is one row (shape (k,)) or n rows (shape (n, k)); single rows\n"
    "broadcast against the others and the outputs get a leading axis of n.";

}  // namespace

// Defined in their own files (bind_*.cpp).
void bind_dataset(py::module_& m);
void bind_learning(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "Bindings of libmpmplan (import the package mpmplan, not this module).";
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  input_error.doc() =
      "Bad input: a file, a key, a value. str(e) is the CLI's message without 'mpm: error: ':\n"
      "the input (file and key, or the argument's name) and the reason.";
  py::register_exception_translator(
      [](std::exception_ptr
             p) {  // NOLINT(performance-unnecessary-value-param): pybind11 takes void(*)(std::exception_ptr)
        try {
          if (p) std::rethrow_exception(p);
        } catch (const InputError& e) {
          // A message may quote bytes of a damaged file that are not UTF-8: replaced, not lost (an
          // undecodable message became an empty one).
          const auto msg = py::reinterpret_steal<py::object>(
              PyUnicode_DecodeUTF8(e.what(), static_cast<py::ssize_t>(std::strlen(e.what())), "replace"));
          PyErr_SetObject(input_error.ptr(), msg.ptr());
        }
      });

  bind_model(m);

  const std::string batch = kBatchNote;
  m.def("fk", &fk, py::arg("model"), py::arg("q"), py::arg("base") = py::none(),
        ("Forward kinematics, Jacobians, singularity and conditioning (`mpm fk --json`).\n\n"
         "q: [thL, thR, th1, th2, th3] (rad, inside the joint limits); base: [x_m, y_m, phi_m]\n"
         "(default 0). Returns a Record: platform (3,) in frame B, pose [x, y, z, phi] (4,),\n"
         "jacobian (4, 5), jacobian_parallel (3, 3), det_a, det_b, singularity ('none' | 'type1'\n"
         "| 'type2' | 'type3'), condition_number, manipulability, null_space (5,). Raises\n"
         "InputError when q is outside the limits or the Delta cannot be assembled." +
         batch)
            .c_str());
  m.def("ik", &ik, py::arg("model"), py::arg("platform") = py::none(), py::kw_only(), py::arg("pose") = py::none(),
        py::arg("base") = py::none(), py::arg("check") = false,
        ("Inverse kinematics of the Delta (`mpm ik --json`): from a platform position in frame B\n"
         "(platform=[xp, yp, zp]) or a world point (pose=[x, y, z], base=[x_m, y_m, phi_m]).\n\n"
         "Returns a Record: reachable, delta [th1, th2, th3] (None/NaN when unreachable), branch\n"
         "('working' | 'other' per limb) or reason (e.g. 'limb 1: out_of_reach'), and the input\n"
         "echoed. check=True raises InputError for an unreachable point instead." +
         batch)
            .c_str());
  m.def("jacobian_derivatives", &jacobian_derivatives, py::arg("model"), py::arg("q"), py::arg("qd") = py::none(),
        py::arg("base") = py::none(),
        ("Analytic derivatives of the Jacobians: Record with jacobian (4, 5), dJ (3, 4, 5) = dJ/dth_k,\n"
         "dJ_dphi (4, 5), dJp (3, 3, 3) = dJp/dth_k and jacobian_dot (4, 5) = dJ/dt along qd (the base\n"
         "yaw rate from the wheel rates)." +
         batch)
            .c_str());
  m.def("dynamics", &dynamics, py::arg("model"), py::arg("q"), py::arg("qd") = py::none(), py::arg("qdd") = py::none(),
        ("Inverse dynamics and its terms at one state (`mpm dynamics --json`): Record with model, tau,\n"
         "mass_matrix (5, 5), gravity, coriolis, friction, energy, kinetic_energy, potential_energy\n"
         "(energy None/NaN for the thesis variants). tau = M qdd + coriolis + gravity + friction." +
         batch)
            .c_str());
  m.def("inverse_dynamics", &inverse_dynamics, py::arg("model"), py::arg("q"), py::arg("qd") = py::none(),
        py::arg("qdd") = py::none(), ("tau = M(q) qdd + c(q, qd) + g(q) + f(qd) (N m)." + batch).c_str());
  m.def("forward_dynamics", &forward_dynamics, py::arg("model"), py::arg("q"), py::arg("qd") = py::none(),
        py::arg("tau") = py::none(), ("qdd = M^{-1} (tau - c - g - f) (rad/s^2)." + batch).c_str());
  m.def("mass_matrix", &mass_matrix, py::arg("model"), py::arg("q"), ("M(q) (5, 5)." + batch).c_str());
  m.def("energy", &energy, py::arg("model"), py::arg("q"), py::arg("qd") = py::none(),
        ("Mechanical energy of the coupled model: Record with kinetic, potential, total (J)." + batch).c_str());
  m.def("inverse_dynamics_derivatives", &inverse_dynamics_derivatives, py::arg("model"), py::arg("q"),
        py::arg("qd") = py::none(), py::arg("qdd") = py::none(),
        ("Exact derivatives of inverse dynamics (forward-mode AD in the library): Record with tau,\n"
         "dtau_ds (5, 8) over s = (x_m, y_m, phi_m, thL, thR, th1, th2, th3), dtau_dq (5, 5) (its last\n"
         "five columns), dtau_dqd (5, 5) and dtau_dqdd (5, 5) = M." +
         batch)
            .c_str());
  m.def("forward_dynamics_derivatives", &forward_dynamics_derivatives, py::arg("model"), py::arg("q"),
        py::arg("qd") = py::none(), py::arg("tau") = py::none(),
        ("Derivatives of forward dynamics from those of inverse dynamics (implicit function theorem):\n"
         "Record with qdd, dqdd_dq (5, 5), dqdd_dqd (5, 5), dqdd_dtau (5, 5) = M^{-1}." +
         batch)
            .c_str());

  bind_cycloid(m);

  const mpm::SimulationOptions d;
  m.def("simulate", &simulate, py::arg("model"), py::arg("scenario") = "line", py::kw_only(),
        py::arg("duration") = d.duration, py::arg("dt") = d.dt, py::arg("kp") = d.gains.kp, py::arg("kd") = d.gains.kd,
        py::arg("self_motion") = d.self_motion_rate, py::arg("joint_limit_gain") = d.joint_limit_gain,
        py::arg("sample_every") = d.sample_every, py::arg("q_home") = py::none(), py::arg("initial_error") = py::none(),
        "Closed-loop task-space control of a thesis scenario (`mpm simulate --json`): 'line',\n"
        "'parabola' or 'hold'; RK4 with step dt for `duration` s, gains K_P = kp I, K_D = kd I,\n"
        "secondary self-motion rate and joint-limit-avoidance gain, every sample_every-th step\n"
        "recorded. q_home (5,) and initial_error (3,) default to the library's. Returns a Record:\n"
        "max_position_error, final_position_error, final_heading_error, max_heading_error,\n"
        "max/final_condition_number, max_joint_limit_violation, joint_limits_ok, the options echoed,\n"
        "and samples (a RecordList: samples.t, samples.pose, samples.pose_desired, ...).");

  bind_planning(m);
  bind_dataset(m);
  bind_learning(m);
}
