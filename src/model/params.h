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
#include <iterator>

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
// The 21 names in the contract's order (method.md section 3): acc_bias_x,
// _y, _z, acc_scale_x, _y, _z, acc_misalign_yx, _zx, _zy, gyro_bias_x, _y,
// _z, gyro_scale_x, _y, _z, gyro_misalign_xy, _xz, _yx, _yz, _zx, _zy.
const std::array<ParamInfo, kNumParams>& ParamTable();

// Access to parameter i of ParamTable().
double& ParamRef(Params& p, int i);
double ParamValue(const Params& p, int i);

// Layout of the Ceres parameter blocks (problems/): a triad's block is
// [bias(3), scale(3), angles], the angles of the accelerometers yx, zx, zy
// (the others are zero by definition of b), those of the gyros all six in
// TriadParams order; the accelerometer block then the gyro block is
// ParamTable() order. The pooled refit of several runs splits each block
// into a bias block (3) and a scale-and-misalignment block (the rest: 6 for
// the accelerometers, 9 for the gyros), shared by the runs while each keeps
// its biases.
constexpr int kBiasBlockSize = 3;
inline constexpr MisalignIndex kAccBlockAngles[] = {kYX, kZX, kZY};
inline constexpr MisalignIndex kGyroBlockAngles[] = {kXY, kXZ, kYX, kYZ, kZX, kZY};
template <Sensor kSensor>
constexpr int kBlockAngles =
    static_cast<int>(kSensor == Sensor::kAcc ? std::size(kAccBlockAngles) : std::size(kGyroBlockAngles));
template <Sensor kSensor>
constexpr int kScaleMisalignSize = 3 + kBlockAngles<kSensor>;
template <Sensor kSensor>
constexpr int kBlockSize = kBiasBlockSize + kScaleMisalignSize<kSensor>;
constexpr int kAccScaleMisalignSize = kScaleMisalignSize<Sensor::kAcc>;
constexpr int kGyroScaleMisalignSize = kScaleMisalignSize<Sensor::kGyro>;
constexpr int kAccBlockSize = kBlockSize<Sensor::kAcc>;
constexpr int kGyroBlockSize = kBlockSize<Sensor::kGyro>;
static_assert(kAccBlockSize + kGyroBlockSize == kNumParams, "the two blocks hold the 21 parameters");

// The misalignment index of angle j of a sensor's block.
template <Sensor kSensor>
constexpr MisalignIndex BlockAngle(int j) {
  return kSensor == Sensor::kAcc ? kAccBlockAngles[j] : kGyroBlockAngles[j];
}

// A triad from its bias and scale-and-misalignment blocks.
template <Sensor kSensor, typename T>
TriadParams<T> TriadFromBlocks(const T* bias, const T* scale_misalign) {
  TriadParams<T> t;  // the angles not in the block stay zero
  for (int i = 0; i < 3; ++i) {
    t.bias[i] = bias[i];
    t.scale[i] = scale_misalign[i];
  }
  for (int j = 0; j < kBlockAngles<kSensor>; ++j) t.misalign[BlockAngle<kSensor>(j)] = scale_misalign[3 + j];
  return t;
}

// A triad from its whole block.
template <Sensor kSensor, typename T>
TriadParams<T> TriadFromBlock(const T* block) {
  return TriadFromBlocks<kSensor>(block, block + kBiasBlockSize);
}

// The inverses: a triad's bias and scale-and-misalignment blocks, and its
// whole block.
template <Sensor kSensor>
void TriadToBlocks(const Triad& t, double* bias, double* scale_misalign) {
  for (int i = 0; i < 3; ++i) {
    bias[i] = t.bias[i];
    scale_misalign[i] = t.scale[i];
  }
  for (int j = 0; j < kBlockAngles<kSensor>; ++j) scale_misalign[3 + j] = t.misalign[BlockAngle<kSensor>(j)];
}

template <Sensor kSensor>
void TriadToBlock(const Triad& t, double* block) {
  TriadToBlocks<kSensor>(t, block, block + kBiasBlockSize);
}

}  // namespace simucal
