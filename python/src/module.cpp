// mpmplan._core — the pybind11 bindings of the library. Every function is a thin call into
// libmpmplan: no kinematics or dynamics is computed here. The Python-facing package is
// python/mpmplan/__init__.py; docs/python.md is the reference.
#include <pybind11/pybind11.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/robot_yaml.hpp"

namespace py = pybind11;

namespace {

// The exception class mpmplan.InputError (a ValueError), created once at import.
PyObject* g_input_error = nullptr;

void bind_model(py::module_& m) {
  py::class_<mpm::Model>(m, "Model",
                         "A robot: geometry, inertia, limits, friction, dynamics variant, gravity.\n"
                         "Constants only; every function takes it as its first argument.")
      .def_readonly("name", &mpm::Model::name, "Name of the robot (the file's `name`).")
      .def_readwrite("gravity", &mpm::Model::gravity, "Gravity along -z (m/s^2).")
      .def("to_yaml", [](const mpm::Model& model) { return mpm::model_to_yaml(model); },
           "The model as robot-file YAML text (load_model/model_from_yaml read it back).")
      .def("__repr__", [](const mpm::Model& model) { return "<mpmplan.Model '" + model.name + "'>"; });

  m.def("load_model", [](const std::string& path) { return mpm::load_model(path); }, py::arg("path"),
        "Reads a robot file (YAML, docs/robot-file.md). Raises InputError naming the file and key.");
  m.def("default_model", []() { return mpm::default_model(); },
        "The embedded thesis robot (examples/robots/thesis.yaml, compiled in).");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "Bindings of libmpmplan (use the package mpmplan, not this module).";
  static py::exception<mpm::InputError> input_error(m, "InputError", PyExc_ValueError);
  g_input_error = input_error.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const mpm::InputError& e) {
      PyErr_SetString(g_input_error, e.what());
    }
  });
  bind_model(m);
}
