// python/src/arrays.hpp: results as numpy arrays, the one way every binding returns
// them (copies: a returned array owns its data and outlives the C++ object).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <vector>

#include <Eigen/Core>

namespace racpy {

namespace py = pybind11;

/// A row-major buffer of n rows of `cols` values as an (n, cols) array (copied).
inline py::array_t<double> rows_array(const std::vector<double>& v, std::size_t n, std::size_t cols) {
  py::array_t<double> a({n, cols});
  if (n * cols) std::memcpy(a.mutable_data(), v.data(), sizeof(double) * n * cols);
  return a;
}
/// The first n values of a buffer as a 1-D array (copied).
template <class T>
py::array_t<T> vector_array(const std::vector<T>& v, std::size_t n) {
  py::array_t<T> a(n);
  if (n) std::memcpy(a.mutable_data(), v.data(), sizeof(T) * n);
  return a;
}
/// An Eigen vector as a 1-D array.
template <typename M>
py::array_t<double> out(const Eigen::MatrixBase<M>& m) {
  static_assert(M::ColsAtCompileTime == 1, "out() is for vectors; out_mat() for matrices");
  py::array_t<double> a(static_cast<py::ssize_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) a.mutable_data()[i] = m(i, 0);
  return a;
}
/// An Eigen matrix as a 2-D array (also when it has one column: M and J of a one-joint chain).
template <typename M>
py::array_t<double> out_mat(const Eigen::MatrixBase<M>& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  double* d = a.mutable_data();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) d[i * m.cols() + j] = m(i, j);
  return a;
}

}  // namespace racpy
