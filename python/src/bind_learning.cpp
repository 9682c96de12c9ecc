// Python bindings: learning (docs/python.md, docs/online.md).
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_learning(py::module_& /*m*/) {}
