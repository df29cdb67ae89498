// The terms beyond the paper's 21 parameters (issue 16; names and units
// fixed by contract.md "Extensions"), their layout and their names. The
// equations they enter are in src/model/extended_model.h.
//
//   G      gyro g-sensitivity, 3x3: y_gyro_i += G_ij f_j (i the gyro, j the
//          specific-force axis), rad/s per m/s^2;      gyro_gsens_ij
//   k2     accelerometer second-order scale, per axis:
//          y_acc_i += k2_i (M_a f)_i^2, 1/(m/s^2);       acc_k2_i
//   r_i    position of accelerometer i from the instrument origin, m
//          (size effect), 3 components each;           acc_lever_i_m_j
//   tau    the gyro samples' time minus the accelerometers', s; time_offset_s
//
// Flat layout (the names table, the Ceres blocks, the preintegration's
// columns), kNumExtParams = 22:
//   [0, 9)   G row-major: gyro_gsens_xx, _xy, _xz, _yx, ..., _zz
//   [9, 12)  k2: acc_k2_x, _y, _z
//   [12, 21) r row-major (row i accelerometer i): acc_lever_x_m_x, acc_lever_x_m_y, ...
//   [21]     tau: time_offset_s
// Each group is modelled or not (ExtendedParams::modelled); zero values,
// or no group modelled, is the paper's model exactly.
#pragma once

#include <array>
#include <string>

#include "src/model/params.h"

namespace simucal {

enum class ExtGroup { kGyroGSens = 0, kAccK2 = 1, kAccLever = 2, kTimeOffset = 3 };
constexpr int kNumExtGroups = 4;
constexpr int kNumExtParams = 22;
inline constexpr ExtGroup kExtGroups[kNumExtGroups] = {ExtGroup::kGyroGSens, ExtGroup::kAccK2, ExtGroup::kAccLever,
                                                       ExtGroup::kTimeOffset};

// Offset and size of each group in the flat layout, in ExtGroup order.
inline constexpr int kExtGroupOffsets[kNumExtGroups] = {0, 9, 12, 21};
inline constexpr int kExtGroupSizes[kNumExtGroups] = {9, 3, 9, 1};
constexpr int ExtGroupOffset(ExtGroup g) { return kExtGroupOffsets[static_cast<int>(g)]; }
constexpr int ExtGroupSize(ExtGroup g) { return kExtGroupSizes[static_cast<int>(g)]; }
static_assert(kExtGroupOffsets[3] + kExtGroupSizes[3] == kNumExtParams, "the groups fill the layout");
constexpr unsigned ExtGroupBit(ExtGroup g) { return 1u << static_cast<int>(g); }
constexpr unsigned kAllExtGroups = (1u << kNumExtGroups) - 1u;

template <typename T>
struct ExtendedParams {
  Mat3<T> gyro_gsens = Mat3<T>::Zero();   // G(i, j), rad/s per m/s^2
  Vec3<T> acc_k2 = Vec3<T>::Zero();       // 1/(m/s^2)
  Mat3<T> acc_lever_m = Mat3<T>::Zero();  // row i: position of accelerometer i, m
  T time_offset_s = T(0);                 // gyro time minus accelerometer time, s
  unsigned modelled = 0;                  // ExtGroupBit of each modelled group

  bool Has(ExtGroup g) const { return (modelled & ExtGroupBit(g)) != 0; }
  bool Any() const { return modelled != 0; }

  // Entry i of the flat layout.
  T& At(int i) {
    if (i < 9) return gyro_gsens(i / 3, i % 3);
    if (i < 12) return acc_k2[i - 9];
    if (i < 21) return acc_lever_m((i - 12) / 3, (i - 12) % 3);
    return time_offset_s;
  }
  const T& At(int i) const { return const_cast<ExtendedParams*>(this)->At(i); }

  template <typename U>
  ExtendedParams<U> Cast() const {
    ExtendedParams<U> out;
    for (int i = 0; i < kNumExtParams; ++i) out.At(i) = U(At(i));
    out.modelled = modelled;
    return out;
  }
};

using Extended = ExtendedParams<double>;

// From the flat layout (22 values); the mask is the caller's.
template <typename T>
ExtendedParams<T> ExtendedFromBlock(const T* block, unsigned modelled) {
  ExtendedParams<T> e;
  for (int i = 0; i < kNumExtParams; ++i) e.At(i) = block[i];
  e.modelled = modelled;
  return e;
}

inline void ExtendedToBlock(const Extended& e, double* block) {
  for (int i = 0; i < kNumExtParams; ++i) block[i] = e.At(i);
}

// The terms with the instrument origin at accelerometer x' (the joint
// problem's gauge, problems/joint_problem.h): each lever arm minus that of
// accelerometer x', which becomes zero. For comparing a truth with an
// estimate.
inline Extended InOriginGauge(const Extended& e) {
  Extended out = e;
  for (int i = 0; i < 3; ++i) out.acc_lever_m.row(i) -= e.acc_lever_m.row(0);
  return out;
}

// Per group (ExtGroup order), a magnitude beyond any unit's, SI: 10 times
// imucal's consumer g-sensitivity (1e-4 rad/s per m/s^2), 1e-4 1/(m/s^2)
// (980 ug/g^2), 10 cm, 0.1 s. A sigma above it observes nothing (the joint
// problem's judgement). The verdict's limit on an estimate depends on the
// unit's grade (PlausibleExtLimit, src/data/grade.h): a consumer gyro's
// g-sensitivity reaches 0.1-0.2 (deg/s)/g, above this bound.
inline constexpr double kExtBeyondAnyUnit[kNumExtGroups] = {1e-4, 1e-4, 0.1, 0.1};

struct ExtParamInfo {
  const char* name;
  ExtGroup group;
  const char* si_unit;
};

// The 22 names in the flat layout's order (contract.md "Extensions").
const std::array<ExtParamInfo, kNumExtParams>& ExtendedParamTable();

// The group's name for people ("gyro g-sensitivity", ...).
const char* ExtGroupName(ExtGroup g);

// The extended terms of a file's parameter map, by name: value_of(name)
// returns the value (std::optional<double>), empty when the name is absent.
// A group is modelled when any of its names is present, and then all of
// them must be: otherwise *missing names the first absent one (and the
// result is not to be used).
template <typename Lookup>
Extended ExtendedFromNames(const Lookup& value_of, std::string* missing) {
  Extended e;
  missing->clear();
  for (ExtGroup g : kExtGroups) {
    int found = 0;
    const char* absent = nullptr;
    for (int i = ExtGroupOffset(g); i < ExtGroupOffset(g) + ExtGroupSize(g); ++i) {
      const auto v = value_of(ExtendedParamTable()[i].name);
      if (v) {
        e.At(i) = *v;
        ++found;
      } else if (absent == nullptr) {
        absent = ExtendedParamTable()[i].name;
      }
    }
    if (found == 0) continue;
    if (absent != nullptr) {
      *missing = absent;
      return e;
    }
    e.modelled |= ExtGroupBit(g);
  }
  return e;
}

}  // namespace simucal
