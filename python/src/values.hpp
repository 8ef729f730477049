// python/src/values.hpp: the one way the bindings read Python values (docs/faults.md).
//
// Arrays: real floating-point or integer numbers of the right shape; anything else
// (strings, complex, bool, datetime64, object, masked arrays, None) is a TypeError
// naming the argument and what was given; a wrong shape is a ValueError. float64
// numpy arrays (exact ndarray, 1-D) are read in place (the fast path of step()).
// Scalars: int (not bool) or float, numpy integer or floating scalars. Config fields
// are registered through RAC_FIELD (getter, setter): a wrong type is a TypeError naming the field and
// the expected type. No rac header: every binding unit includes it (support.hpp adds
// the batch runner of the two-link study on top).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>

#include <Eigen/Core>

namespace racpy {

namespace py = pybind11;

[[noreturn]] inline void raise(PyObject* type, const std::string& msg) {
  PyErr_SetString(type, msg.c_str());
  throw py::error_already_set();
}

inline bool is_bool(PyObject* o) {
  if (PyBool_Check(o)) return true;
  const auto& api = py::detail::npy_api::get();
  // numpy.bool_ scalar: a numpy generic of kind 'b'
  if (!api.PyArray_Check_(o) && PyObject_HasAttrString(o, "dtype") && PyObject_HasAttrString(o, "item")) {
    py::handle h(o);
    try {
      return std::string(py::str(h.attr("dtype").attr("kind"))) == "b";
    } catch (py::error_already_set&) {
      return false;
    }
  }
  return false;
}

/// numpy dtype kind of a real number: float, signed or unsigned integer.
inline bool real_kind(const py::handle& dtype) {
  const char k = std::string(py::str(dtype.attr("kind")))[0];
  return k == 'f' || k == 'i' || k == 'u';
}

/// A real scalar: int (not bool), float, numpy integer or floating scalar.
inline bool is_real_scalar(const py::handle& obj) {
  PyObject* o = obj.ptr();
  if (PyBool_Check(o)) return false;
  if (PyFloat_Check(o) || PyLong_Check(o)) return true;
  const auto& api = py::detail::npy_api::get();
  if (api.PyArray_Check_(o)) return false;
  static PyObject* generic = py::object(py::module_::import("numpy").attr("generic")).release().ptr();
  if (PyObject_IsInstance(o, generic) == 1) return real_kind(obj.attr("dtype"));
  return false;
}

/// "str", "numpy.ndarray of dtype complex128", "list containing str", ... for messages.
inline std::string describe(const py::handle& obj) {
  const auto& api = py::detail::npy_api::get();
  const std::string tname = py::str(py::type::handle_of(obj).attr("__name__"));
  if (api.PyArray_Check_(obj.ptr()))
    return "a numpy " + tname + " of dtype " + std::string(py::str(obj.attr("dtype")));
  if (PyList_Check(obj.ptr()) || PyTuple_Check(obj.ptr())) {
    for (auto item : obj) {
      if (PyList_Check(item.ptr()) || PyTuple_Check(item.ptr())) return "a " + tname + " of " + describe(item);
      if (is_real_scalar(item)) continue;
      return "a " + tname + " containing " + std::string(py::str(py::type::handle_of(item).attr("__name__")));
    }
    return "a " + tname;
  }
  return "a " + tname;
}

inline PyObject* masked_array_type() {
  static PyObject* t = py::object(py::module_::import("numpy.ma").attr("MaskedArray")).release().ptr();
  return t;
}

// Elements of a list/tuple (nested up to 2 levels): real scalars only.
inline bool real_sequence(const py::handle& obj, int depth) {
  for (auto item : obj) {
    if (is_real_scalar(item)) continue;
    if (depth > 0 && (PyList_Check(item.ptr()) || PyTuple_Check(item.ptr())) && real_sequence(item, depth - 1)) continue;
    return false;
  }
  return true;
}

using f64array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// obj as a C-contiguous float64 array, when it holds real numbers only; else a
/// TypeError "<name> must be <expected>; got <what>".
inline f64array real_array(const py::handle& obj, const std::string& name, const std::string& expected) {
  const auto& api = py::detail::npy_api::get();
  auto type_error = [&](const std::string& what) {
    raise(PyExc_TypeError, name + " must be " + expected + " of real numbers (float or int); got " + what);
  };
  py::object src = py::reinterpret_borrow<py::object>(obj);
  if (!api.PyArray_Check_(obj.ptr())) {
    if (is_bool(obj.ptr())) type_error("a bool");
    if (is_real_scalar(obj)) {
      // scalar: converted below
    } else if (PyList_Check(obj.ptr()) || PyTuple_Check(obj.ptr())) {
      if (!real_sequence(obj, 2)) type_error(describe(obj));
    } else if (py::hasattr(obj, "__array__") && !PyUnicode_Check(obj.ptr()) && !PyBytes_Check(obj.ptr())) {
      try {
        src = py::module_::import("numpy").attr("asarray")(obj);  // array-likes (pandas, ...): their own dtype
      } catch (py::error_already_set&) {
        type_error(describe(obj));
      }
    } else {
      type_error(describe(obj));
    }
  }
  if (api.PyArray_Check_(src.ptr())) {
    if (PyObject_IsInstance(src.ptr(), masked_array_type()) == 1) type_error("a masked array (fill it first)");
    if (!real_kind(src.attr("dtype"))) type_error(describe(src));
  }
  try {
    f64array a = f64array::ensure(src);
    if (!a) throw py::error_already_set();
    return a;
  } catch (py::error_already_set& e) {
    raise(PyExc_ValueError, name + " could not be converted to float64 (" + std::string(e.what()) + ")");
  }
}

/// A 1-D float64 numpy ndarray (exactly, not a subclass) of length N (any stride;
/// writable if asked), else nullptr: the fast path, checked on numpy's struct directly
/// (PyArray_FromAny costs more than the controller step).
template <int N>
inline const py::detail::PyArray_Proxy* f64_array(const py::handle& obj, bool writable = false) {
  const auto& api = py::detail::npy_api::get();
  if (Py_TYPE(obj.ptr()) != api.PyArray_Type_) return nullptr;
  const auto* p = py::detail::array_proxy(obj.ptr());
  static PyObject* const f64 = py::dtype::of<double>().release().ptr();  // kept for the process
  if (p->nd != 1 || p->dimensions[0] != N || (writable && !(p->flags & py::detail::npy_api::NPY_ARRAY_WRITEABLE_)) ||
      !api.PyArray_EquivTypes_(p->descr, f64))
    return nullptr;
  return p;
}

/// Real array-like -> fixed-size Eigen vector of N, named in every error. A scalar is
/// broadcast to every entry when `allow_scalar`.
template <int N>
Eigen::Matrix<double, N, 1> to_vec(const py::handle& obj, const char* name, bool allow_scalar = true) {
  Eigen::Matrix<double, N, 1> v;
  if (const auto* p = f64_array<N>(obj)) {
    for (int i = 0; i < N; ++i) std::memcpy(&v[i], p->data + i * p->strides[0], sizeof(double));
    return v;
  }
  const std::string shape = "(" + std::to_string(N) + ",)";
  const f64array a = real_array(obj, name, std::string("an array of shape ") + shape + (allow_scalar ? " or a scalar" : ""));
  if (a.ndim() == 0 && allow_scalar) {
    v.setConstant(*a.data());
  } else if (a.ndim() == 1 && a.shape(0) == N) {
    std::memcpy(v.data(), a.data(), sizeof(double) * N);
  } else {
    std::string got = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
    got += a.ndim() == 1 ? ",)" : ")";
    raise(PyExc_ValueError, std::string(name) + " must have shape " + shape + (allow_scalar ? " or be a scalar" : "") +
                                " (got shape " + got + ")");
  }
  return v;
}

/// A real number (int or float, numpy integer or floating scalar; not bool).
inline double to_real(const py::handle& obj, const std::string& name) {
  PyObject* o = obj.ptr();
  if (PyFloat_CheckExact(o)) return PyFloat_AS_DOUBLE(o);  // fast path
  if (!is_real_scalar(obj))
    raise(PyExc_TypeError, name + " must be a real number (float or int); got " + describe(obj));
  const double v = PyFloat_AsDouble(o);
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    raise(PyExc_ValueError, name + " does not fit a float64");
  }
  return v;
}

/// An integer (int or numpy integer; not bool, not float) in [lo, hi].
inline long long to_integer(const py::handle& obj, const std::string& name, long long lo, long long hi) {
  PyObject* o = obj.ptr();
  bool ok = !PyBool_Check(o) && PyLong_Check(o);
  if (!ok && !PyFloat_Check(o) && is_real_scalar(obj)) ok = std::string(py::str(obj.attr("dtype").attr("kind"))) != "f";
  if (!ok) raise(PyExc_TypeError, name + " must be an integer (int); got " + describe(obj));
  const py::int_ as_int = py::reinterpret_steal<py::int_>(PyNumber_Index(o));
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(as_int.ptr(), &overflow);
  if (overflow != 0 || v < lo || v > hi)
    raise(PyExc_ValueError, name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                                std::string(py::str(obj)) + ")");
  return v;
}

inline std::uint64_t to_uint64(const py::handle& obj, const std::string& name) {
  PyObject* o = obj.ptr();
  bool ok = !PyBool_Check(o) && PyLong_Check(o);
  if (!ok && !PyFloat_Check(o) && is_real_scalar(obj)) ok = std::string(py::str(obj.attr("dtype").attr("kind"))) != "f";
  if (!ok) raise(PyExc_TypeError, name + " must be an integer (int); got " + describe(obj));
  const py::int_ as_int = py::reinterpret_steal<py::int_>(PyNumber_Index(o));
  const unsigned long long v = PyLong_AsUnsignedLongLong(as_int.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    raise(PyExc_ValueError, name + " must be in [0, 2^64 - 1] (got " + std::string(py::str(obj)) + ")");
  }
  return v;
}

/// True or False (or a numpy.bool_); 0, 1, None and strings are refused.
inline bool to_bool(const py::handle& obj, const std::string& name) {
  if (obj.ptr() == Py_True) return true;
  if (obj.ptr() == Py_False) return false;
  if (is_bool(obj.ptr())) return PyObject_IsTrue(obj.ptr()) == 1;
  raise(PyExc_TypeError, name + " must be a bool (True or False); got " + describe(obj));
}

/// An instance of the bound class T (exactly T or a subclass).
template <typename T>
const T& to_object(const py::handle& obj, const std::string& name) {
  if (!py::isinstance<T>(obj)) {
    const std::string tn = py::str(py::type::of<T>().attr("__name__"));
    raise(PyExc_TypeError, name + " must be a " + tn + "; got " + describe(obj));
  }
  return obj.cast<const T&>();
}

/// An enum value, or its name (a str; unknown names are a ValueError).
template <typename E>
E to_enum(const py::handle& obj, const std::string& name) {
  py::object cls = py::type::of(py::cast(static_cast<E>(0)));
  py::dict members = cls.attr("__members__");
  std::string names;
  for (auto kv : members) names += (names.empty() ? "" : ", ") + py::cast<std::string>(kv.first);
  if (PyUnicode_Check(obj.ptr())) {
    const std::string s = obj.cast<std::string>();
    for (auto kv : members)
      if (py::cast<std::string>(kv.first) == s) return py::cast<E>(kv.second);
    raise(PyExc_ValueError, name + " must be one of " + names + " (got '" + s + "')");
  }
  if (py::isinstance(obj, cls)) return obj.cast<E>();
  raise(PyExc_TypeError, name + " must be a " + std::string(py::str(cls.attr("__name__"))) + " or one of its names (" +
                             names + "); got " + describe(obj));
}

template <typename T>
struct is_eigen_vec : std::false_type {};
template <int N>
struct is_eigen_vec<Eigen::Matrix<double, N, 1>> : std::true_type {};

/// Read-only numpy copy of a small Eigen object (so `cfg.K[0] = 1` fails loudly
/// instead of silently editing a temporary).
template <typename M>
py::array ro_copy(const M& m) {
  py::array a;
  if constexpr (M::ColsAtCompileTime == 1) {
    a = py::array_t<double>(M::RowsAtCompileTime);
    std::memcpy(a.mutable_data(), m.data(), sizeof(double) * M::RowsAtCompileTime);
  } else {
    Eigen::Matrix<double, M::RowsAtCompileTime, M::ColsAtCompileTime, Eigen::RowMajor> r = m;
    a = py::array_t<double>({M::RowsAtCompileTime, M::ColsAtCompileTime});
    std::memcpy(a.mutable_data(), r.data(), sizeof(double) * r.size());
  }
  a.attr("flags").attr("writeable") = false;
  return a;
}

/// Convert a Python value to a field of type T, naming `name` in every error.
template <typename T>
T from_py(const py::handle& v, const std::string& name) {
  if constexpr (std::is_same_v<T, double>) return to_real(v, name);
  else if constexpr (std::is_same_v<T, bool>) return to_bool(v, name);
  else if constexpr (std::is_same_v<T, int>)
    return static_cast<int>(to_integer(v, name, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  else if constexpr (std::is_same_v<T, std::uint64_t>) return to_uint64(v, name);
  else if constexpr (std::is_enum_v<T>) return to_enum<T>(v, name);
  else if constexpr (is_eigen_vec<T>::value) return to_vec<T::RowsAtCompileTime>(v, name.c_str(), true);
  else return to_object<T>(v, name);
}

/// Getter and setter of field `pm` for class_::def_property (which returns the getter's
/// reference with reference_internal: sub-structs are edited in place); vectors come
/// back as read-only copies. RAC_FIELD(Cls, f) spells both, naming "Cls.f" on error.
/// Cls is the bound class; the field may be declared in a base C of it (rac::ControllerConfig's
/// adaptation::LawOptions), and the accessors still take Cls, the type pybind11 knows.
template <typename Cls, typename C, typename T>
auto getter(T C::*pm) {
  static_assert(std::is_base_of_v<C, Cls>, "the field must belong to the bound class or a base of it");
  if constexpr (is_eigen_vec<T>::value) return [pm](const Cls& s) { return ro_copy(s.*pm); };
  else return [pm](Cls& s) -> T& { return s.*pm; };
}
template <typename Cls, typename C, typename T>
auto setter(T C::*pm, const char* name) {
  static_assert(std::is_base_of_v<C, Cls>, "the field must belong to the bound class or a base of it");
  return [pm, name](Cls& s, const py::handle& v) { s.*pm = from_py<T>(v, name); };
}
#define RAC_FIELD(Cls, f) racpy::getter<Cls>(&Cls::f), racpy::setter<Cls>(&Cls::f, #Cls "." #f)

}  // namespace racpy
