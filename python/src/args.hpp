#pragma once
// Scalar and path arguments of the bindings (module.cpp, bind_*.cpp), checked like the CLI's
// options: a bad value -- a string for a number, a float for an integer, an integer out of range,
// an empty path -- is an mpm::InputError naming the argument (mpmplan.InputError), not the
// TypeError or RuntimeError that pybind11's own conversions would raise.
#include <pybind11/pybind11.h>

#include <string>

#include "mpm/io/error.hpp"

namespace mpm_python {

namespace py = pybind11;

// str(obj) for a message, cut to 40 characters.
inline std::string shown(const py::handle& obj) {
  const std::string s = py::str(obj);
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

// An integer in [lo, hi]: a Python int or anything with __index__ (NumPy integers); not a bool,
// not a float. `what` completes "expected ...".
inline long long int_arg(const py::handle& obj, const std::string& name, long long lo, long long hi,
                         const std::string& what = "an integer") {
  if (py::isinstance<py::bool_>(obj) || !PyIndex_Check(obj.ptr()))
    throw mpm::InputError(name, "expected " + what + ", got '" + shown(obj) + "'");
  const auto i = py::reinterpret_steal<py::object>(PyNumber_Index(obj.ptr()));
  if (!i) throw py::error_already_set();
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow != 0 || v < lo || v > hi)
    throw mpm::InputError(name,
                          "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + shown(obj));
  return v;
}

// A real number: an int, a float or a NumPy scalar (anything with __float__); not a bool, not a
// string. Its finiteness and range are the caller's checks.
inline double number_arg(const py::handle& obj, const std::string& name) {
  if (!py::isinstance<py::bool_>(obj) && !py::isinstance<py::str>(obj) && !py::isinstance<py::bytes>(obj)) {
    const double v = PyFloat_AsDouble(obj.ptr());
    if (!(v == -1.0 && PyErr_Occurred())) return v;
    PyErr_Clear();
  }
  throw mpm::InputError(name, "expected a number, got '" + shown(obj) + "'");
}

// A file path: str, bytes or os.PathLike (anything else: os.fspath's TypeError); not empty, and
// without a NUL character (the C++ name would end there).
inline std::string path_arg(const py::handle& obj, const std::string& name) {
  const std::string s = py::module_::import("os").attr("fsencode")(obj).cast<py::bytes>();
  if (s.empty()) throw mpm::InputError(name, "expected a file name, got an empty string");
  if (s.find('\0') != std::string::npos) throw mpm::InputError(name, "contains a NUL character");
  return s;
}

}  // namespace mpm_python
