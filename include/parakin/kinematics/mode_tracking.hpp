// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Assembly-mode tracking for the closed-form FDP (thesis 1.3.2, 2.2.6, 4.2): of every mode
/// fdp() returns, the one continuous with the previous cycle's pose, and a verdict that
/// says when continuity cannot decide. Near an uncertainty configuration two modes meet;
/// there the nearest mode may be the wrong one, and the tracker says `ambiguous` instead of
/// silently switching (what a warm-started iteration does, test/eval/eval_mode_tracking.cpp).
///
/// Distances are between branch-end point sets: the largest |p_i - p_i'| over the branch
/// ends (model length unit, frame F0), which is frame-free and has the units of the sensor
/// errors. Works for any solution set whose elements have `points` (an array of branch ends
/// in F0): FdpResult::solutions, FourBranchFdpResult::solutions.
/// Real-time safe: no allocation, no exceptions, O(modes) work.

#include <algorithm>
#include <cstdint>
#include <limits>

#include <array>

#include "parakin/geometry/transform.hpp"
#include "parakin/kinematics/newton.hpp"

namespace parakin {

/// Whether continuity decided the mode track_mode chose.
enum class ModeVerdict : std::uint8_t {
  tracked,    ///< one mode is continuous with the previous pose, the others are far enough
  ambiguous,  ///< another mode is within the ambiguity distance: continuity cannot decide
  jumped,     ///< the nearest mode is farther from the previous pose than max_step
  none,       ///< no mode to choose from
};

/// The enumerator's name, e.g. "ambiguous" (a static string).
inline const char* to_string(ModeVerdict v) {
  switch (v) {
    case ModeVerdict::tracked:
      return "tracked";
    case ModeVerdict::ambiguous:
      return "ambiguous";
    case ModeVerdict::jumped:
      return "jumped";
    case ModeVerdict::none:
      return "none";
  }
  return "none";
}

/// Options of track_mode (model length unit), in Real: `ModeTrackingOptions` in double;
/// a tracker of float points keeps a float copy (no double arithmetic per cycle).
template <class Real>
struct BasicModeTrackingOptions {
  /// Two modes whose branch ends come within this of each other are indistinguishable by
  /// continuity: set it above the branch-end motion per cycle plus the sensor noise (the
  /// miss tolerance). Also ambiguous: a second mode no farther than this beyond the nearest
  /// one from the previous pose.
  Real ambiguity_distance = Real(0.05);
  /// Largest plausible branch-end motion per cycle; <= 0: unlimited.
  Real max_step = Real(0);
  /// ModeTracker: compare with the constant-velocity prediction 2 p_k - p_(k-1) instead of
  /// the previous pose. Through an uncertainty configuration the true mode passes its
  /// partner, which the previous pose alone then mistakes for the continuation
  /// (test/bench/RESULTS.md: the previous pose was silently wrong on such crossings, the
  /// prediction never).
  bool extrapolate = true;

  /// The same options in another value type.
  template <class To>
  BasicModeTrackingOptions<To> cast() const {
    return {To(ambiguity_distance), To(max_step), extrapolate};
  }
};
using ModeTrackingOptions = BasicModeTrackingOptions<double>;  ///< in double: the host's

/// What track_mode chose (distances in Real; `ModeTrack` in double).
template <class Real>
struct BasicModeTrack {
  int index = -1;                                     ///< the chosen mode (nearest the previous pose), -1 if none
  ModeVerdict verdict = ModeVerdict::none;            ///< whether continuity decided it
  Real step = std::numeric_limits<Real>::infinity();  ///< its distance from the previous pose
  /// Distance from the chosen mode to the nearest other mode (infinity if it is the only one).
  Real separation = std::numeric_limits<Real>::infinity();
  /// The nearest other mode's distance from the previous pose, minus `step` (infinity if none).
  Real margin = std::numeric_limits<Real>::infinity();
};
using ModeTrack = BasicModeTrack<double>;  ///< in double: the host's

/// Largest distance between corresponding points of two point sets (in the points' plain
/// scalar: float for float points).
template <class Points>
auto point_set_distance(const Points& a, const Points& b) {
  RealOf<typename Points::value_type::Scalar> d(0);
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, value_of((a[i] - b[i]).norm()));
  return d;
}

/// The mode of `solutions` continuous with `previous` (branch ends in F0 at the previous
/// cycle), and whether continuity decides it (see ModeVerdict); distances in the options'
/// Real. Real-time safe.
template <class Solutions, class Points, class Real>
BasicModeTrack<Real> track_mode(const Solutions& solutions, const Points& previous,
                                const BasicModeTrackingOptions<Real>& options) {
  BasicModeTrack<Real> t;
  const int n = int(solutions.size());
  Real second = std::numeric_limits<Real>::infinity();
  for (int k = 0; k < n; ++k) {
    const Real d = Real(point_set_distance(solutions[k].points, previous));
    if (d < t.step) {
      second = t.step;
      t.step = d;
      t.index = k;
    } else if (d < second) {
      second = d;
    }
  }
  if (t.index < 0) return t;
  for (int k = 0; k < n; ++k)
    if (k != t.index)
      t.separation = std::min(t.separation, Real(point_set_distance(solutions[k].points, solutions[t.index].points)));
  t.margin = second - t.step;
  if (options.max_step > 0 && t.step > options.max_step) {
    t.verdict = ModeVerdict::jumped;
  } else if (t.separation <= options.ambiguity_distance || t.margin <= options.ambiguity_distance) {
    t.verdict = ModeVerdict::ambiguous;
  } else {
    t.verdict = ModeVerdict::tracked;
  }
  return t;
}
/// The same with the default options.
template <class Solutions, class Points>
ModeTrack track_mode(const Solutions& solutions, const Points& previous) {
  return track_mode(solutions, previous, ModeTrackingOptions{});
}

/// The tracker the estimator (estimation/estimator.hpp) runs: the last two chosen point
/// sets (N branch ends, F0) and the options. Each update() compares the solutions with the
/// constant-velocity prediction 2 p_k - p_(k-1) (with one cycle of history: p_k), and
/// refuses (index -1, verdict `jumped`, history forgotten) a nearest mode farther than
/// max_step (> 0) from the prediction: the tracked mode is lost and what is left is another.
/// With no history it starts from the reference given to start_from() (the rest pose): the
/// nearest mode when it is under `start_ratio` times as far as the next one, else none
/// (index -1, `ambiguous`); without a reference it takes the only mode, or says
/// `ambiguous` (index 0) among several. Real-time safe: fixed size, no allocation.
template <class Scalar, int N>
class ModeTracker {
 public:
  using Points = std::array<Vector3<Scalar>, N>;  ///< one mode's branch ends in F0 (model unit)
  using Real = RealOf<Scalar>;                    ///< the distances' arithmetic (float for float)

  /// A tracker with no history and no start reference.
  explicit ModeTracker(const ModeTrackingOptions& options = {})
      : options_(options), real_options_(options.template cast<Real>()) {
    for (int i = 0; i < N; ++i) last_[i] = before_[i] = start_[i] = Vector3<Scalar>::Zero();
  }

  /// Tracks from a known pose (one cycle of history: no prediction yet).
  void reset(const Points& points) {
    last_ = before_ = points;
    count_ = 1;
  }
  /// The reference the first update() after clear() starts from (e.g. the rest pose).
  void start_from(const Points& reference, double start_ratio = 0.5) {
    start_ = reference;
    start_ratio_ = Real(start_ratio);
    has_start_ = true;
  }
  /// Forget the history (the next update starts afresh).
  void clear() { count_ = 0; }
  /// True while there is history: a mode chosen, or given to reset(), since construction,
  /// clear() or a jump.
  bool initialised() const { return count_ > 0; }
  /// The branch ends of the last chosen mode (or those given to reset()); meaningful while
  /// initialised().
  const Points& points() const { return last_; }
  /// The options in use; set_options() applies from the next update(), history kept.
  ///@{
  const ModeTrackingOptions& options() const { return options_; }
  void set_options(const ModeTrackingOptions& options) {
    options_ = options;
    real_options_ = options.template cast<Real>();
  }
  ///@}

  /// Chooses the mode of `solutions` (any sequence whose elements have `points`, N branch
  /// ends in F0) continuous with the history, as described above, and records it. The
  /// returned index is into `solutions`; -1 when none is taken.
  template <class Solutions>
  BasicModeTrack<Real> update(const Solutions& solutions) {
    BasicModeTrack<Real> t;
    if (count_ == 0 && !has_start_) {
      if (solutions.size() == 0) return t;
      t.index = 0;
      t.verdict = solutions.size() == 1 ? ModeVerdict::tracked : ModeVerdict::ambiguous;
      reset(solutions[0].points);
      return t;
    }
    BasicModeTrackingOptions<Real> o = real_options_;
    if (count_ < 2) o.max_step = Real(0);  // no prediction to bound the step from
    Points reference = count_ == 0 ? start_ : last_;
    if (options_.extrapolate && count_ > 1)
      for (int i = 0; i < N; ++i) reference[i] = Scalar(2) * last_[i] - before_[i];
    t = track_mode(solutions, reference, o);
    if (t.index < 0) return t;
    if (count_ == 0 && !(t.step < start_ratio_ * (t.step + t.margin))) {
      t.index = -1;
      t.verdict = ModeVerdict::ambiguous;
      return t;
    }
    if (t.verdict == ModeVerdict::jumped) {
      t.index = -1;
      count_ = 0;
      return t;
    }
    before_ = count_ == 0 ? solutions[t.index].points : last_;
    last_ = solutions[t.index].points;
    count_ = count_ == 0 ? 1 : 2;
    return t;
  }

 private:
  ModeTrackingOptions options_;
  BasicModeTrackingOptions<Real> real_options_;
  Points last_, before_, start_;
  Real start_ratio_ = Real(0.5);
  bool has_start_ = false;
  int count_ = 0;
};

/// The assembly mode the device was in at `previous`, continued to the readings of
/// `q_sensed` by least squares (the unsensed joints of `previous` as the start). Near an
/// uncertainty configuration two modes merge and, with noisy readings, the closed form may
/// return neither of them, or only the other: this keeps the tracked one. Appended to
/// `result` (status ok) as an approximate solution when its RMS edge error is within
/// `miss_tolerance` (model unit) and no solution already there is that mode (every branch
/// end within 1e-3 of the length scale). True if appended. Real-time safe.
template <class Scalar>
bool add_continued_mode(const Model<Scalar>& model, const Data<Scalar>& data, const Sensed& sensed,
                        const Joints<Scalar>& q_sensed, const Joints<Scalar>& previous,
                        const typename detail::NonDeduced<Scalar>::type& miss_tolerance, FdpResult<Scalar>& result) {
  Joints<Scalar> q = previous;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (sensed[i][j]) q[i][j] = q_sensed[i][j];
  if (!detail::all_finite(q)) return false;
  const Scalar residual = refine_unsensed(model, data, sensed, q, 10, Scalar(1e-12));
  if (!(value_of(residual) <= value_of(Scalar(miss_tolerance)))) return false;
  std::array<Vector3<Scalar>, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = branch_end(model, data, i, q[i]);
  using Real = RealOf<Scalar>;
  const Real same = Real(1e-3) * Real(data.length_scale);
  for (const FdpSolution<Scalar>& sol : result.solutions) {
    Real d(0);
    for (int i = 0; i < 3; ++i) d = std::max(d, Real(value_of((sol.points[i] - p[i]).norm())));
    if (d < same) return false;
  }
  if (!result.solutions.grow()) return false;
  FdpSolution<Scalar>& sol = result.solutions.back();
  sol.points = p;
  sol.joints = q;
  sol.pose = platform_from_points(data, p);
  sol.residual = residual;
  sol.approximate = true;
  result.status = FdpStatus::ok;
  return true;
}

}  // namespace parakin
