// Python bindings: dataset (docs/python.md, docs/online.md).
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_dataset(py::module_& /*m*/) {}
