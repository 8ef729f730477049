// Bindings for the comparison/robustness study (rac.study). Registered from
// bindings.cpp through bind_study(m).
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_study(py::module_& m) { (void)m; }
