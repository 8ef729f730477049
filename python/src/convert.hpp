// python/src/convert.hpp: the one conversion of Python arguments into C++ values for
// every binding (arrays of a stated shape, numbers, transforms, chain descriptions):
// a wrong type, shape or a non-finite entry is a ValueError naming the argument, so no
// NaN and no out-of-bounds read ever reaches the C++ core.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "arrays.hpp"
#include "rac/chain/description.hpp"
#include "values.hpp"

namespace racpy {

namespace py = pybind11;
using rac::ChainDescription;
using rac::JointDescription;
using rac::JointType;
using rac::Transform;

using F64 = f64array;

inline std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// obj as a C-contiguous float64 array of real numbers (values.hpp's rules: bool,
/// complex, strings, datetimes, objects and masked arrays are a TypeError naming `name`).
inline F64 as_f64(py::handle obj, const std::string& name, const std::string& want) {
  return real_array(obj, name, "an array of shape " + want);
}

template <typename M>
void check_finite(const M& v, const std::string& name) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v.data()[i]))
      throw py::value_error(name + " must be finite (entry " + std::to_string(i) + " is " +
                            std::to_string(v.data()[i]) + ")");
}

/// (R,) float array -> fixed-size vector; ValueError naming `name`.
template <int R>
Eigen::Matrix<double, R, 1> read_vec(py::handle obj, const std::string& name, bool finite = true) {
  const std::string want = "(" + std::to_string(R) + ",)";
  F64 a = as_f64(obj, name, want);
  if (a.ndim() != 1 || a.shape(0) != R) throw py::value_error(name + " must have shape " + want + " (got " + shape_str(a) + ")");
  Eigen::Matrix<double, R, 1> v;
  for (int i = 0; i < R; ++i) v[i] = a.data()[i];
  if (finite) check_finite(v, name);
  return v;
}

/// (4, 4) homogeneous transform -> Transform; ValueError naming `name`.
inline rac::Transform read_transform(py::handle obj, const std::string& name) {
  F64 a = as_f64(obj, name, "(4, 4)");
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(name + " must have shape (4, 4) (got " + shape_str(a) + ")");
  const double* d = a.data();
  Transform T;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) T.R(i, j) = d[4 * i + j];
    T.p[i] = d[4 * i + 3];
  }
  for (int k = 0; k < 16; ++k)  // a NaN anywhere is named as such, not as a bad last row
    if (!std::isfinite(d[k])) throw py::value_error(name + " must be finite (entry [" + std::to_string(k / 4) + ", " +
                                                    std::to_string(k % 4) + "] is " + std::to_string(d[k]) + ")");
  if (!(d[12] == 0.0 && d[13] == 0.0 && d[14] == 0.0 && d[15] == 1.0))
    throw py::value_error(name + " must be homogeneous (last row 0 0 0 1)");
  return T;
}

inline py::array_t<double> transform_array(const rac::Transform& T) {
  py::array_t<double> a({4, 4});
  double* d = a.mutable_data();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) d[4 * i + j] = T.R(i, j);
    d[4 * i + 3] = T.p[i];
  }
  d[12] = d[13] = d[14] = 0.0;
  d[15] = 1.0;
  return a;
}


template <typename T>
T get_or(const py::dict& d, const char* key, const T& fallback, const std::string& where) {
  if (!d.contains(key)) return fallback;
  try {
    return py::cast<T>(d[key]);
  } catch (const py::cast_error&) {
    throw py::value_error(where + "." + key + " has the wrong type");
  }
}

inline double get_num(const py::dict& d, const char* key, double fallback, const std::string& where) {
  if (!d.contains(key)) return fallback;
  return to_real(d[key], where + "." + key);
}

/// A ChainDescription from the dict of rac.urdf.ChainDescription.to_dict() (the same
/// fields as rac/chain/description.hpp; transforms as 4x4 arrays, type "revolute" or
/// "prismatic"). Missing optional fields take the C++ defaults.
inline rac::ChainDescription description_from_dict(const py::dict& d) {
  ChainDescription c;
  const std::string w = "description";
  c.name = get_or<std::string>(d, "name", "", w);
  c.base_link = get_or<std::string>(d, "base_link", "", w);
  c.tip_link = get_or<std::string>(d, "tip_link", "", w);
  if (d.contains("tip")) c.tip = read_transform(d["tip"], w + ".tip");
  if (d.contains("gravity")) c.gravity = read_vec<3>(d["gravity"], w + ".gravity");
  c.inertia_tolerance = get_num(d, "inertia_tolerance", c.inertia_tolerance, w);
  if (!d.contains("joints")) throw py::value_error(w + ".joints is missing");
  py::list joints;
  try {
    joints = py::list(d["joints"]);
  } catch (...) {
    throw py::value_error(w + ".joints must be a list of dicts");
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string wj = w + ".joints[" + std::to_string(i) + "]";
    if (!py::isinstance<py::dict>(joints[i])) throw py::value_error(wj + " must be a dict");
    py::dict jd = joints[i].cast<py::dict>();
    JointDescription j;
    j.name = get_or<std::string>(jd, "name", "joint" + std::to_string(i + 1), wj);
    j.link = get_or<std::string>(jd, "link", "link" + std::to_string(i + 1), wj);
    const std::string type = get_or<std::string>(jd, "type", "revolute", wj);
    if (type == "revolute") {
      j.type = JointType::revolute;
    } else if (type == "prismatic") {
      j.type = JointType::prismatic;
    } else {
      throw py::value_error(wj + ".type must be 'revolute' or 'prismatic' (got '" + type + "')");
    }
    if (jd.contains("placement")) j.placement = read_transform(jd["placement"], wj + ".placement");
    if (jd.contains("axis")) j.axis = read_vec<3>(jd["axis"], wj + ".axis");
    if (!jd.contains("inertia")) throw py::value_error(wj + ".inertia (10 parameters) is missing");
    j.inertia = read_vec<10>(jd["inertia"], wj + ".inertia");
    j.lower = get_num(jd, "lower", j.lower, wj);
    j.upper = get_num(jd, "upper", j.upper, wj);
    j.velocity = get_num(jd, "velocity", j.velocity, wj);
    j.effort = get_num(jd, "effort", j.effort, wj);
    j.damping = get_num(jd, "damping", j.damping, wj);
    j.friction = get_num(jd, "friction", j.friction, wj);
    c.joints.push_back(j);
  }
  return c;
}

inline py::dict description_to_dict(const rac::ChainDescription& c) {
  py::dict d;
  d["name"] = c.name;
  d["base_link"] = c.base_link;
  d["tip_link"] = c.tip_link;
  py::list joints;
  for (const auto& j : c.joints) {
    py::dict jd;
    jd["name"] = j.name;
    jd["link"] = j.link;
    jd["type"] = j.type == JointType::revolute ? "revolute" : "prismatic";
    jd["placement"] = transform_array(j.placement);
    jd["axis"] = out(j.axis);
    jd["inertia"] = out(j.inertia);
    jd["lower"] = j.lower;
    jd["upper"] = j.upper;
    jd["velocity"] = j.velocity;
    jd["effort"] = j.effort;
    jd["damping"] = j.damping;
    jd["friction"] = j.friction;
    joints.append(jd);
  }
  d["joints"] = joints;
  d["tip"] = transform_array(c.tip);
  d["gravity"] = out(c.gravity);
  d["inertia_tolerance"] = c.inertia_tolerance;
  return d;
}


/// (n,) float array of a size known at run time -> an Eigen vector type V (bounded or
/// dynamic); ValueError naming `name`.
template <class V>
V read_vector(py::handle obj, const std::string& name, Eigen::Index n, bool finite = true) {
  const std::string want = "(" + std::to_string(n) + ",)";
  F64 a = as_f64(obj, name, want);
  if (a.ndim() != 1 || a.shape(0) != n) throw py::value_error(name + " must have shape " + want + " (got " + shape_str(a) + ")");
  V v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = a.data()[i];
  if (finite) check_finite(v, name);
  return v;
}

/// (r, c) float array -> an Eigen matrix type Mt; ValueError naming `name`.
template <class Mt>
Mt read_matrix(py::handle obj, const std::string& name, Eigen::Index r, Eigen::Index c) {
  const std::string want = "(" + std::to_string(r) + ", " + std::to_string(c) + ")";
  F64 a = as_f64(obj, name, want);
  if (a.ndim() != 2 || a.shape(0) != r || a.shape(1) != c)
    throw py::value_error(name + " must have shape " + want + " (got " + shape_str(a) + ")");
  Mt m(r, c);
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) m(i, j) = a.data()[i * c + j];
  check_finite(m, name);
  return m;
}

}  // namespace racpy
