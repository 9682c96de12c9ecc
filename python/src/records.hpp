#pragma once
// Results as mpmplan.Record, shared by the binding files (module.cpp, bind_*.cpp).
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>

namespace mpm_python {

namespace py = pybind11;

// The CLI's --json text of `j` (its stdout, newline included), wrapped as a Record whose
// to_json() returns exactly that text.
inline py::object record_from_json(const nlohmann::json& j) {
  return py::module_::import("mpmplan._records").attr("Record").attr("from_json")(j.dump(2) + "\n");
}

// The same, with some attributes replaced (to_dict/to_json stay the CLI's).
inline py::object record_from_json(const nlohmann::json& j, const py::dict& overrides) {
  return py::module_::import("mpmplan._records").attr("Record").attr("from_json")(j.dump(2) + "\n", overrides);
}

}  // namespace mpm_python
