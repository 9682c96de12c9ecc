// Python bindings: the online planner (docs/python.md, docs/online.md).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/online.hpp"
#include "args.hpp"
#include "records.hpp"

namespace py = pybind11;

namespace {

// A loaded model with its workspace: queries reuse the buffers (one query at a time per object).
struct OnlinePlanner {
  std::string path;
  mpm::planning::OnlineModel model;
  std::unique_ptr<mpm::planning::OnlineWorkspace> ws;
};

mpm::Vector5 vector5(const std::vector<double>& v, const std::string& name) {
  if (v.size() != 5) throw mpm::InputError(name, "expected 5 joint angles [thL, thR, th1, th2, th3]");
  mpm::Vector5 q;
  for (int i = 0; i < 5; ++i) {
    if (!std::isfinite(v[i])) throw mpm::InputError(name + "[" + std::to_string(i) + "]", "value must be finite");
    q[i] = v[i];
  }
  return q;
}

// The options both bindings share, with the CLI's checks of --dense.
mpm::planning::OnlineOptions online_options(const py::object& dense, const py::object& retry_stretched,
                                            const py::object& retime) {
  mpm::planning::OnlineOptions opt;
  opt.dense_samples = static_cast<int>(mpm_python::int_arg(dense, "dense", 0, 1000));
  if (!py::isinstance<py::bool_>(retry_stretched)) throw mpm::InputError("retry_stretched", "expected True or False");
  opt.retry_stretched = retry_stretched.cast<bool>();
  if (!py::isinstance<py::bool_>(retime)) throw mpm::InputError("retime", "expected True or False");
  opt.retime = retime.cast<bool>();
  return opt;
}

// Named by its file, as the CLI does: online_plan's own check can only say "online model".
void check_planner_robot(const OnlinePlanner& p, const mpm::Model& robot) {
  mpm::validate_model(robot, "robot");
  if (p.model.robot_digest != mpm::model_digest(robot))
    throw mpm::InputError(p.path, "trained for the robot with digest " + p.model.robot_digest + ", not this one (" +
                                      mpm::model_digest(robot) + "): train one for this robot (mpm train)");
}

}  // namespace

void bind_learning(py::module_& m) {
  py::class_<OnlinePlanner>(m, "OnlinePlanner",
                            "A trained AL-ANFIS online planner (a model file of `mpm train`); see online().")
      .def(py::init([](const py::object& path) {
             auto p = std::make_unique<OnlinePlanner>();
             p->path = mpm_python::path_arg(path, "path");
             p->model = mpm::planning::load_online_model(p->path);
             p->ws = std::make_unique<mpm::planning::OnlineWorkspace>(p->model);
             return p;
           }),
           py::arg("path"), "Loads a model file written by `mpm train`.")
      .def_property_readonly("path", [](const OnlinePlanner& p) { return p.path; })
      .def_property_readonly("robot_digest", [](const OnlinePlanner& p) { return p.model.robot_digest; })
      .def_property_readonly("N", [](const OnlinePlanner& p) { return p.model.N; })
      .def_property_readonly("basis_functions", [](const OnlinePlanner& p) { return p.model.basis_functions; })
      .def_property_readonly("rules", [](const OnlinePlanner& p) { return p.model.anfis.rules(); })
      .def_property_readonly("training", [](const OnlinePlanner& p) {
        return py::module_::import("json").attr("loads")(p.model.training.dump());
      });
  m.def(
      "_online",
      [](OnlinePlanner& p, const mpm::Model& robot, const std::vector<double>& start, const std::vector<double>& goal,
         const std::vector<double>& base, const py::object& dense, const py::object& max_time_scale,
         const py::object& retry_stretched, const py::object& retime) {
        if (base.size() != 3) throw mpm::InputError("base", "expected [x, y, phi]");
        mpm::planning::OnlineOptions opt = online_options(dense, retry_stretched, retime);
        // The CLI's check of --max-time-scale.
        opt.max_time_scale = mpm_python::number_arg(max_time_scale, "max_time_scale");
        if (!(opt.max_time_scale >= 1 && opt.max_time_scale <= 1e3))
          throw mpm::InputError("max_time_scale", "expected 1 to 1000");
        check_planner_robot(p, robot);
        const mpm::planning::OnlineResult r = mpm::planning::online_plan(
            robot, p.model, *p.ws, vector5(start, "start"), vector5(goal, "goal"), {base[0], base[1], base[2]}, opt);
        return mpm_python::record_from_json(mpm::planning::online_result_to_json(r, p.path));
      },
      py::arg("planner"), py::arg("robot"), py::arg("start"), py::arg("goal"), py::arg("base"), py::arg("dense"),
      py::arg("max_time_scale"), py::arg("retry_stretched"), py::arg("retime"));
  m.def(
      "_evaluate",
      [](OnlinePlanner& p, const mpm::Model& robot, const std::vector<py::object>& data, const py::object& dense,
         const py::object& retry_stretched, const py::object& retime) {
        const mpm::planning::OnlineOptions opt = online_options(dense, retry_stretched, retime);
        check_planner_robot(p, robot);
        std::vector<std::string> files;
        for (size_t i = 0; i < data.size(); ++i)
          files.push_back(mpm_python::path_arg(data[i], "data[" + std::to_string(i) + "]"));
        mpm::planning::OnlineEvaluation ev;
        {
          py::gil_scoped_release release;  // minutes for large datasets
          ev = mpm::planning::evaluate_online_model_on_files(robot, p.model, files, opt);
        }
        nlohmann::json j = mpm::planning::online_evaluation_to_json(ev);
        j["model"] = p.path;
        nlohmann::json rows = nlohmann::json::array();
        for (const auto& e : ev.pairs)
          rows.push_back({{"file", e.file},
                          {"index", e.index},
                          {"status", e.status},
                          {"in_domain", e.in_domain},
                          {"scaled", e.scaled},
                          {"retimed", e.retimed},
                          {"time_scale", e.time_scale},
                          {"joint_rmse", e.joint_rmse},
                          {"cost_ratio", e.cost_ratio},
                          {"total_us", e.total_us}});
        j["rows"] = std::move(rows);
        return py::module_::import("json").attr("loads")(j.dump());
      },
      py::arg("planner"), py::arg("robot"), py::arg("data"), py::arg("dense"), py::arg("retry_stretched"),
      py::arg("retime"));
}
