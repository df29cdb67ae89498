// Attitude parameter blocks: a unit quaternion [w, x, y, z] on Ceres'
// QuaternionManifold, representing L = C_b^n. Helpers to and from Eigen's
// column-major matrices, and the rotation vector of a near-identity
// rotation (autodiff-safe at the identity).
#pragma once

#include <ceres/rotation.h>

#include "src/model/params.h"

namespace simucal {

template <typename T>
Mat3<T> QuaternionToAttitude(const T* q) {
  Mat3<T> l;
  ceres::QuaternionToRotation(q, ceres::ColumnMajorAdapter3x3(l.data()));
  return l;
}

inline void AttitudeToQuaternion(const Mat3<double>& l, double* q) {
  ceres::RotationMatrixToQuaternion(ceres::ColumnMajorAdapter3x3(l.data()), q);
}

// Rotation vector of r (assumed a rotation matrix).
template <typename T>
Vec3<T> RotationVector(const Mat3<T>& r) {
  Vec3<T> aa;
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(r.data()), aa.data());
  return aa;
}

}  // namespace simucal
