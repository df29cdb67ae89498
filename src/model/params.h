// The 21 accuracy parameters of a strapdown IMU (method.md section 3).
//
// One triad (accelerometers or gyros) is described by
//   bias     b  (m/s^2 or rad/s), not scaled;
//   scale    k  (dimensionless), S = diag(1 + k);
//   misalign the axis angles of (P1), rad, stored in the order
//            xy, xz, yx, yz, zx, zy  (sensor axis p toward instrument axis q).
// The accelerometer triad defines the instrument frame, so its angles
// xy, xz and yz are zero by construction; only yx, zx, zy are parameters.
#pragma once

#include <array>
#include <map>
#include <string>

#include <Eigen/Core>

namespace simucal {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// Index of each axis angle inside TriadParams::misalign.
enum MisalignIndex { kXY = 0, kXZ = 1, kYX = 2, kYZ = 3, kZX = 4, kZY = 5 };

template <typename T>
struct TriadParams {
  Vec3<T> bias = Vec3<T>::Zero();
  Vec3<T> scale = Vec3<T>::Zero();
  Eigen::Matrix<T, 6, 1> misalign = Eigen::Matrix<T, 6, 1>::Zero();

  template <typename U>
  TriadParams<U> Cast() const {
    TriadParams<U> out;
    out.bias = bias.template cast<U>();
    out.scale = scale.template cast<U>();
    out.misalign = misalign.template cast<U>();
    return out;
  }
};

template <typename T>
struct ImuParams {
  TriadParams<T> acc;
  TriadParams<T> gyro;
};

using Triad = TriadParams<double>;
using Params = ImuParams<double>;

enum class Sensor { kAcc, kGyro };
enum class Field { kBias, kScale, kMisalign };

// One entry of the contract's parameter list.
struct ParamInfo {
  const char* name;
  Sensor sensor;
  Field field;
  int index;  // axis 0..2 for bias/scale, MisalignIndex for misalign
};

constexpr int kNumParams = 21;
// The 21 names in the contract's order (method.md section 3).
const std::array<ParamInfo, kNumParams>& ParamTable();

// Access to parameter i of ParamTable().
double& ParamRef(Params& p, int i);
double ParamValue(const Params& p, int i);

// Name -> value, SI units; every one of the 21 names.
std::map<std::string, double> ToNameMap(const Params& p);
// Throws std::invalid_argument naming the first missing key.
Params FromNameMap(const std::map<std::string, double>& m);

// Layout of the Ceres parameter blocks (problems/): accelerometers
// [bias(3), scale(3), yx, zx, zy] and gyros [bias(3), scale(3), misalign(6)].
constexpr int kAccBlockSize = 9;
constexpr int kGyroBlockSize = 12;

template <typename T>
TriadParams<T> AccFromBlock(const T* p) {
  TriadParams<T> t;
  for (int i = 0; i < 3; ++i) {
    t.bias[i] = p[i];
    t.scale[i] = p[3 + i];
  }
  t.misalign.setConstant(T(0));
  t.misalign[kYX] = p[6];
  t.misalign[kZX] = p[7];
  t.misalign[kZY] = p[8];
  return t;
}

template <typename T>
TriadParams<T> GyroFromBlock(const T* p) {
  TriadParams<T> t;
  for (int i = 0; i < 3; ++i) {
    t.bias[i] = p[i];
    t.scale[i] = p[3 + i];
  }
  for (int i = 0; i < 6; ++i) t.misalign[i] = p[6 + i];
  return t;
}

void AccToBlock(const Triad& t, double* p);
void GyroToBlock(const Triad& t, double* p);

// The same layouts split into a bias block (3) and the rest: scale
// factors and angles, accelerometers (6) [scale(3), yx, zx, zy], gyros (9)
// [scale(3), misalign(6)]. The pooled refit of several runs shares the rest
// blocks while each run keeps its biases.
constexpr int kBiasBlockSize = 3;
constexpr int kAccRestSize = kAccBlockSize - kBiasBlockSize;
constexpr int kGyroRestSize = kGyroBlockSize - kBiasBlockSize;

template <typename T, int kRest>
TriadParams<T> TriadFromBlocks(const T* bias, const T* rest) {
  T p[kBiasBlockSize + kRest];
  for (int i = 0; i < kBiasBlockSize; ++i) p[i] = bias[i];
  for (int i = 0; i < kRest; ++i) p[kBiasBlockSize + i] = rest[i];
  return kRest == kAccRestSize ? AccFromBlock(p) : GyroFromBlock(p);
}

}  // namespace simucal
