// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Calibration parameters by name on the existing Model (thesis eqs. 5.12, 5.19, 5.26,
/// Table 5.1), and the three model levels of thesis 5.2.
///
/// Per branch X (the branch's name, A B C on the RSI device), in this order:
///   g_X h_X rb_X phi_X zb_X alphab_X l_X k_X n_X m_X alpha1_X beta1_X alpha2_X alpha3_X
///   gain_X1 offset_X1 gain_X2 offset_X2 gain_X3 offset_X3
/// mapped onto the model (Table 5.1, modified DH with Hayati's beta at joint 1):
///   g = joints[0].a, alpha1 = joints[0].alpha, beta1 = joints[0].beta,
///   m = joints[1].a, k = joints[1].d, alpha2 = joints[1].alpha,
///   n = joints[2].a, l = joints[2].d, alpha3 = joints[2].alpha,
///   h = centre_3.z (the spherical centre along the last axis),
///   rb phi zb alphab = base (eq. 5.22), gain_Xj offset_Xj = sensors[j-1] (eq. D.1).
/// Lengths in the model's unit, angles in radians, gains in rad (or length) per count.
///
/// Setup-time code (allocates, throws std::invalid_argument); header-only, no Ceres.

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "parakin/model/model.hpp"

namespace parakin::calibration {

/// The parameters of one branch, in the naming order above.
enum class Kind : int {
  g,
  h,
  rb,
  phi,
  zb,
  alphab,
  l,
  k,
  n,
  m,
  alpha1,
  beta1,
  alpha2,
  alpha3,
  gain1,
  offset1,
  gain2,
  offset2,
  gain3,
  offset3,
};
/// Parameters per branch (the kinds) and in all (three branches).
///@{
inline constexpr int kinds_per_branch = 20;
inline constexpr int parameter_count = 3 * kinds_per_branch;
///@}

/// The name of kind `k` without the branch: "g", "alphab", ...; "gain" or "offset" for
/// every sensor kind (a static string).
inline const char* kind_stem(Kind k) {
  static const char* stems[kinds_per_branch] = {"g",    "h",      "rb",   "phi",    "zb",    "alphab", "l",
                                                "k",    "n",      "m",    "alpha1", "beta1", "alpha2", "alpha3",
                                                "gain", "offset", "gain", "offset", "gain",  "offset"};
  return stems[int(k)];
}
/// Whether `k` is a potentiometer gain, an offset, or either (a sensor parameter).
///@{
inline bool is_gain(Kind k) { return k == Kind::gain1 || k == Kind::gain2 || k == Kind::gain3; }
inline bool is_offset(Kind k) { return k == Kind::offset1 || k == Kind::offset2 || k == Kind::offset3; }
inline bool is_sensor(Kind k) { return int(k) >= int(Kind::gain1); }
///@}
/// The joint (0..2) of a sensor parameter.
inline int sensor_joint(Kind k) { return (int(k) - int(Kind::gain1)) / 2; }
/// Lengths (model unit) versus angles and sensor parameters.
inline bool is_length(Kind k) {
  return k == Kind::g || k == Kind::h || k == Kind::rb || k == Kind::zb || k == Kind::l || k == Kind::k ||
         k == Kind::n || k == Kind::m;
}

/// Index 0..59 of a parameter: branch-major, then Kind.
inline int parameter_index(int branch, Kind k) { return branch * kinds_per_branch + int(k); }
/// The branch (0..2) and the kind of parameter `index` (0..59, not checked).
///@{
inline int branch_of(int index) { return index / kinds_per_branch; }
inline Kind kind_of(int index) { return Kind(index % kinds_per_branch); }
///@}

/// The name of parameter `index` on `model` (e.g. "alphab_B", "gain_C3").
template <class Scalar>
std::string parameter_name(const Model<Scalar>& model, int index) {
  const Kind k = kind_of(index);
  const std::string& x = model.branches[branch_of(index)].name;
  if (is_sensor(k)) return std::string(kind_stem(k)) + "_" + x + std::to_string(sensor_joint(k) + 1);
  return std::string(kind_stem(k)) + "_" + x;
}

/// The model field of parameter `index` (a reference into `model`).
template <class Scalar>
Scalar& parameter(Model<Scalar>& model, int index) {
  Branch<Scalar>& b = model.branches[branch_of(index)];
  switch (kind_of(index)) {
    case Kind::g:
      return b.joints[0].a;
    case Kind::h:
      return b.centre_3.z();
    case Kind::rb:
      return b.base.r_b;
    case Kind::phi:
      return b.base.phi;
    case Kind::zb:
      return b.base.z_b;
    case Kind::alphab:
      return b.base.alpha_b;
    case Kind::l:
      return b.joints[2].d;
    case Kind::k:
      return b.joints[1].d;
    case Kind::n:
      return b.joints[2].a;
    case Kind::m:
      return b.joints[1].a;
    case Kind::alpha1:
      return b.joints[0].alpha;
    case Kind::beta1:
      return b.joints[0].beta;
    case Kind::alpha2:
      return b.joints[1].alpha;
    case Kind::alpha3:
      return b.joints[2].alpha;
    case Kind::gain1:
      return b.sensors[0].gain;
    case Kind::offset1:
      return b.sensors[0].offset;
    case Kind::gain2:
      return b.sensors[1].gain;
    case Kind::offset2:
      return b.sensors[1].offset;
    case Kind::gain3:
      return b.sensors[2].gain;
    case Kind::offset3:
      return b.sensors[2].offset;
  }
  return b.joints[0].a;
}
/// The value of parameter `index` of `model`.
template <class Scalar>
Scalar parameter(const Model<Scalar>& model, int index) {
  return parameter(const_cast<Model<Scalar>&>(model), index);
}

/// All 60 parameter values of `model`, by index.
template <class Scalar>
std::array<Scalar, parameter_count> parameter_values(const Model<Scalar>& model) {
  std::array<Scalar, parameter_count> v;
  for (int i = 0; i < parameter_count; ++i) v[i] = parameter(model, i);
  return v;
}

/// The index of parameter `name` on `model`; -1 if there is none.
template <class Scalar>
int find_parameter(const Model<Scalar>& model, const std::string& name) {
  for (int i = 0; i < parameter_count; ++i)
    if (parameter_name(model, i) == name) return i;
  return -1;
}

/// Thesis 5.2: original (eq. 5.12 + potentiometers, 29 free), improved (eq. 5.19, 44 free),
/// complete (eq. 5.26, 59 free). phi of the first branch is fixed at every level.
enum class Level : int { original, improved, complete };

/// Reads "original", "improved" or "complete" into `out`; false, `out` unchanged, for any
/// other text.
inline bool level_from_string(const std::string& s, Level& out) {
  if (s == "original")
    out = Level::original;
  else if (s == "improved")
    out = Level::improved;
  else if (s == "complete")
    out = Level::complete;
  else
    return false;
  return true;
}
/// The level's name as level_from_string() reads it (a static string).
inline const char* to_string(Level l) {
  switch (l) {
    case Level::original:
      return "original";
    case Level::improved:
      return "improved";
    case Level::complete:
      return "complete";
  }
  return "?";
}

/// Whether parameter kind `k` belongs to `level`.
inline bool in_level(Kind k, Level level) {
  switch (k) {
    case Kind::g:
    case Kind::h:
    case Kind::rb:
    case Kind::phi:
      return true;
    case Kind::zb:
    case Kind::alphab:
    case Kind::l:
    case Kind::k:
    case Kind::n:
      return level != Level::original;
    case Kind::m:
    case Kind::alpha1:
    case Kind::beta1:
    case Kind::alpha2:
    case Kind::alpha3:
      return level == Level::complete;
    default:
      return true;  // potentiometers
  }
}

namespace detail {
/// Glob match with '*' (any run of characters).
inline bool glob_match(const char* pattern, const char* s) {
  if (*pattern == '\0') return *s == '\0';
  if (*pattern == '*') return glob_match(pattern + 1, s) || (*s != '\0' && glob_match(pattern, s + 1));
  return *pattern == *s && glob_match(pattern + 1, s + 1);
}

inline std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text + ",") {
    if (c == ',' || c == ' ') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  return out;
}
}  // namespace detail

/// The parameters a name, group or pattern selects: a parameter name (`h_A`), a glob over
/// names (`zb_*`, `*_B`, `gain_*`), or a group: `pots` (every gain and offset), `gains`,
/// `offsets`, `geometry` (every non-sensor parameter). Throws std::invalid_argument
/// ("unknown parameter NAME") when it selects nothing.
template <class Scalar>
std::vector<int> select_names(const Model<Scalar>& model, const std::string& token) {
  std::vector<int> out;
  for (int i = 0; i < parameter_count; ++i) {
    const Kind k = kind_of(i);
    bool hit = false;
    if (token == "pots")
      hit = is_sensor(k);
    else if (token == "gains")
      hit = is_gain(k);
    else if (token == "offsets")
      hit = is_offset(k);
    else if (token == "geometry")
      hit = !is_sensor(k);
    else
      hit = detail::glob_match(token.c_str(), parameter_name(model, i).c_str());
    if (hit) out.push_back(i);
  }
  if (out.empty()) throw std::invalid_argument("unknown parameter \"" + token + "\"");
  return out;
}

/// Which of the 60 parameters are free: those of `level` except phi of the first branch,
/// plus every parameter `free_list` selects, minus every one `fix_list` selects
/// (comma-separated names, globs or groups, see select_names). Throws std::invalid_argument.
template <class Scalar>
std::array<bool, parameter_count> free_parameters(const Model<Scalar>& model, Level level,
                                                  const std::string& free_list = "", const std::string& fix_list = "") {
  std::array<bool, parameter_count> f{};
  for (int i = 0; i < parameter_count; ++i)
    f[i] = in_level(kind_of(i), level) && !(branch_of(i) == 0 && kind_of(i) == Kind::phi);
  for (const std::string& t : detail::split_names(free_list))
    for (int i : select_names(model, t)) f[i] = true;
  for (const std::string& t : detail::split_names(fix_list))
    for (int i : select_names(model, t)) f[i] = false;
  return f;
}

}  // namespace parakin::calibration
