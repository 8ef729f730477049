// rac/task/robots/make_transform.hpp: a Transform from a row-major rotation and a
// translation (used by the generated robot headers of this folder).
#pragma once

#include <array>

#include "rac/chain/description.hpp"

namespace rac {
namespace robots {

inline Transform make_transform(const std::array<double, 9>& R, const std::array<double, 3>& p) {
  Transform T;
  T.R << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  T.p = Eigen::Vector3d(p[0], p[1], p[2]);
  return T;
}

}  // namespace robots
}  // namespace rac
