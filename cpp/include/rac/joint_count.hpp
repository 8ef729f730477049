// rac/joint_count.hpp: the joint count of the N-joint types, fixed or bounded dynamic.
//
// Every chain-side template (SerialChain<N>, ChainData<N>, the algorithms of rac/chain/,
// ChainModel<N>, TaskController<ChainModel<N>, Task>, ChainPlant<N>, LoadIdentifier<N>,
// ChainTaskSimulation<N, Task>) takes either a compile-time joint count N >= 1 or
// N = kDynamicJoints (= Eigen::Dynamic): the count is then chosen at run time (the
// ChainDescription's), between 1 and kMaxJoints, and every vector and matrix keeps
// storage for kMaxJoints inline (Eigen's MaxRows/MaxCols template parameters): no heap
// allocation anywhere a fixed N has none. For a fixed N each alias below is exactly the
// type it was before (Eigen's defaults for MaxRows, MaxCols and the storage order).
#pragma once

#include <Eigen/Core>

namespace rac {

/// N of the joint-count templates for a count chosen at run time (at most kMaxJoints).
constexpr int kDynamicJoints = Eigen::Dynamic;
/// The largest run-time joint count of the kDynamicJoints types.
constexpr int kMaxJoints = 12;

/// Storage bound of an N-sized dimension: N, or kMaxJoints for kDynamicJoints.
template <int N>
constexpr int max_joints_v = (N == kDynamicJoints ? kMaxJoints : N);
/// Compile-time size of a dimension of K values per joint: K N, or Dynamic.
template <int N, int K>
constexpr int per_joint_v = (N == kDynamicJoints ? Eigen::Dynamic : K * N);
/// Its storage bound: K max_joints_v<N>.
template <int N, int K>
constexpr int max_per_joint_v = K * max_joints_v<N>;

namespace joint_detail {
/// Eigen's default storage order of an R x C matrix (row vectors row-major).
template <int R, int C>
constexpr int default_options_v = (R == 1 && C != 1) ? Eigen::RowMajor : Eigen::ColMajor;
}  // namespace joint_detail

/// R x C doubles with the storage bounds MR x MC (Eigen's default storage order):
/// BoundedMatrix<R, C> is Eigen::Matrix<double, R, C>.
template <int R, int C, int MR = R, int MC = C>
using BoundedMatrix = Eigen::Matrix<double, R, C, joint_detail::default_options_v<MR, MC>, MR, MC>;

/// N x C (C fixed: a block of columns per joint row, e.g. N x 10).
template <int N, int C>
using JointRowsMat = BoundedMatrix<N, C, max_joints_v<N>, C>;
/// R x N (R fixed: a task Jacobian, M x N).
template <int R, int N>
using JointColsMat = BoundedMatrix<R, N, R, max_joints_v<N>>;

/// Zero for a fixed-size type; empty (size 0 in its dynamic dimensions) otherwise:
/// the default value of a joint-sized member, sized later to the run-time count.
template <class V>
inline V zero_or_empty() {
  if constexpr (V::SizeAtCompileTime == Eigen::Dynamic)
    return V();
  else
    return V::Zero();
}
/// The constant c for a fixed-size type; empty otherwise (as zero_or_empty).
template <class V>
inline V constant_or_empty(double c) {
  if constexpr (V::SizeAtCompileTime == Eigen::Dynamic)
    return V();
  else
    return V::Constant(c);
}
/// The identity for a fixed-size type; empty otherwise (as zero_or_empty).
template <class V>
inline V identity_or_empty() {
  if constexpr (V::SizeAtCompileTime == Eigen::Dynamic)
    return V();
  else
    return V::Identity();
}
/// An uninitialised object of `rows` x `cols` (fixed sizes: the type's own, not read).
template <class V>
inline V uninitialised(Eigen::Index rows, Eigen::Index cols = 1) {
  if constexpr (V::SizeAtCompileTime == Eigen::Dynamic) {
    return V(rows, cols);  // a prvalue: no copy of the bounded storage
  } else {
    (void)rows;
    (void)cols;
    return V();
  }
}

}  // namespace rac
