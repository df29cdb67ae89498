// Strapdown attitude integration on a turntable (method.md 5.5).
//
// The attitude L = C_b^n of a unit on the Earth-fixed table obeys
//   dL/dt = L [omega_b x] - [Omega_n x] L,
// whose exact solution splits into an n-side and a b-side factor:
//   L(t) = Exp(-Omega_n t) L(0) E_b(t),   dE_b/dt = E_b [omega_b x].
// E_b is advanced per sample with the rotation vector of the gyro
// increment plus the classic two-sample coning term (1/12) d_prev x d.
#pragma once

#include "src/model/frames.h"
#include "src/model/params.h"

namespace simucal {

// The coning-corrected rotation vector of one sample, phi = d + (1/12)
// d_prev x d, d the sample's corrected gyro increment and d_prev the one
// before it (for the first sample of a stretch phi = d). The one copy: the
// integrator below and the joint problem's preintegrated turns
// (cost_functions/turn_preintegration.cc) both use it, so the closed form
// and the joint solve integrate a turn alike.
template <typename T>
Vec3<T> ConingRotationVector(const Vec3<T>& d_prev, const Vec3<T>& d) {
  return d + d_prev.cross(d) / T(12);
}

template <typename T>
class StrapdownIntegrator {
 public:
  StrapdownIntegrator() = default;

  // Advances the body factor by one corrected gyro increment (rad, in b).
  void Add(const Vec3<T>& dtheta_b, const T& dt) {
    AddWith(dtheta_b, dt, [](const Vec3<T>& phi) { return ExpSO3(phi); });
  }

  // Add with another evaluation of ExpSO3 (ExpSO3Small: the same rotation
  // to rounding).
  template <typename Exp>
  void AddWith(const Vec3<T>& dtheta_b, const T& dt, const Exp& exp) {
    const Vec3<T> phi = has_prev_ ? ConingRotationVector(prev_, dtheta_b) : dtheta_b;
    body_ = body_ * exp(phi);
    prev_ = dtheta_b;
    has_prev_ = true;
    elapsed_s_ += dt;
  }

  // L at the end, from L at the start (Earth rate compensated).
  Mat3<T> Attitude(const Mat3<T>& l_start, const Vec3<T>& earth_rate_n) const {
    return ExpSO3<T>(-earth_rate_n * elapsed_s_) * l_start * body_;
  }

  const Mat3<T>& body() const { return body_; }
  const T& elapsed_s() const { return elapsed_s_; }

 private:
  Mat3<T> body_ = Mat3<T>::Identity();
  Vec3<T> prev_ = Vec3<T>::Zero();
  bool has_prev_ = false;
  T elapsed_s_ = T(0);
};

}  // namespace simucal
