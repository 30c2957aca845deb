// SPDX-License-Identifier: BSD-3-Clause
// Counts logs and recordings as NumPy arrays (parakin.Log), the simulated device's data
// (calibration/experiment.hpp), and the estimation pipeline hcd runs
// (estimation/estimator.hpp) over a counts array: one sample, or N with the GIL released.

#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <memory>
#include <type_traits>
#include <vector>

#include "common.hpp"
#include "parakin/calibration/experiment.hpp"
#include "parakin/drivers/recording.hpp"
#include "parakin/estimation/estimator.hpp"
#include "parakin/io/counts_log.hpp"

namespace parakin::python {

namespace {
constexpr py::ssize_t channels = device::max_channels;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::vector<device::Frame> frames_of(const LogObject& log, const std::string& where) {
  const Array counts = as_array(log.counts, {-1, channels}, where + ": counts");
  const py::ssize_t N = counts.shape(0);
  const bool has_status = !log.status.is_none();
  py::array_t<std::uint8_t> status;
  if (has_status) {
    status = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(log.status);
    if (!status || status.ndim() != 2 || status.shape(0) != N || status.shape(1) != channels)
      value_error(where, "status: expected shape (N, 32) like counts");
  }
  Array t;
  if (!log.t_s.is_none()) t = as_array(log.t_s, {N}, where + ": t_s");
  std::vector<device::Frame> frames(N);
  for (py::ssize_t n = 0; n < N; ++n) {
    device::Frame& f = frames[n];
    f.seq = std::uint64_t(n);
    const double ts = log.t_s.is_none() ? double(n) * 1e-3 : t.at(n);
    f.t_mono_ns = std::isfinite(ts) ? std::int64_t(std::llround(ts * 1e9)) : std::int64_t(n) * 1000000;
    for (py::ssize_t c = 0; c < channels; ++c) {
      const double v = counts.at(n, c);
      std::uint8_t st = std::isfinite(v) ? 1 : 0;
      if (has_status) {
        st = status.at(n, c);
        if (st > 3) value_error(where, "status: codes are 0 missing, 1 ok, 2 stale, 3 out of range");
        if (st != 0 && !std::isfinite(v))
          value_error(where, "counts: row " + std::to_string(n) + " channel " + std::to_string(c) +
                                 " is not finite but its status is not missing");
      }
      f.status[c] = device::ChannelStatus(st);
      f.counts[c] = st ? v : 0;
    }
  }
  return frames;
}

bool fixture_of(const LogObject& log, py::ssize_t n, std::array<double, 6>& out) {
  if (log.fixture.is_none()) return false;
  const Array a = as_array(log.fixture, {-1, 6}, "Log: fixture");
  if (n >= a.shape(0)) value_error("Log: fixture", "fewer rows than counts");
  for (int k = 0; k < 6; ++k) out[k] = a.at(n, k);
  return std::isfinite(out[0]);
}

namespace {

/// The arrays of a log from frames (and fixture poses where known).
LogObject log_of(const std::vector<device::Frame>& frames, const std::vector<const std::array<double, 6>*>& fixture) {
  const py::ssize_t N = py::ssize_t(frames.size());
  py::array_t<double> counts({N, channels}), t({N});
  py::array_t<std::uint8_t> status({N, channels});
  bool any_fixture = false;
  for (const auto* f : fixture) any_fixture = any_fixture || f;
  py::array_t<double> fix({any_fixture ? N : 0, py::ssize_t(6)});
  for (py::ssize_t n = 0; n < N; ++n) {
    const device::Frame& f = frames[n];
    t.mutable_at(n) = double(f.t_mono_ns) * 1e-9;
    for (py::ssize_t c = 0; c < channels; ++c) {
      status.mutable_at(n, c) = std::uint8_t(f.status[c]);
      counts.mutable_at(n, c) = f.status[c] == device::ChannelStatus::missing ? nan : f.counts[c];
    }
    if (any_fixture)
      for (int k = 0; k < 6; ++k) fix.mutable_at(n, k) = fixture[n] ? (*fixture[n])[k] : nan;
  }
  LogObject log;
  log.counts = counts;
  log.status = status;
  log.t_s = t;
  log.fixture = any_fixture ? py::object(fix) : py::none();
  log.joints = py::none();
  log.poses = py::none();
  return log;
}

LogObject load_log(const std::string& path) {
  if (drivers::is_recording_file(path)) {
    const drivers::Recording r = drivers::read_recording(path);
    LogObject log = log_of(r.frames, std::vector<const std::array<double, 6>*>(r.frames.size(), nullptr));
    log.rate_hz = r.rate_hz;
    log.warning = r.error;
    return log;
  }
  const CountsLog csv = load_counts_log(path);
  std::vector<device::Frame> frames;
  std::vector<const std::array<double, 6>*> fixture;
  for (const CountsRow& row : csv.rows) {
    frames.push_back(row.frame);
    fixture.push_back(row.has_fixture ? &row.fixture : nullptr);
  }
  LogObject log = log_of(frames, fixture);
  if (!csv.columns.time) log.t_s = py::array_t<double>(py::ssize_t(frames.size())).attr("__mul__")(nan);
  return log;
}

void save_log(const LogObject& log, const std::string& path) {
  const std::vector<device::Frame> frames = frames_of(log, "Log.save");
  CountsLog csv;
  csv.columns.time = !log.t_s.is_none();
  csv.columns.fixture = !log.fixture.is_none();
  for (int c = 0; c < channels; ++c) {
    bool used = false;
    for (const device::Frame& f : frames) used = used || f.status[c] != device::ChannelStatus::missing;
    if (used) csv.columns.channels.push_back(c);
  }
  for (std::size_t n = 0; n < frames.size(); ++n) {
    CountsRow row;
    row.frame = frames[n];
    row.time_s = double(frames[n].t_mono_ns) * 1e-9;
    row.has_fixture = fixture_of(log, py::ssize_t(n), row.fixture);
    if (csv.columns.fixture && !row.has_fixture)
      value_error("Log.save", "a CSV has fixture poses on every row or none");
    csv.rows.push_back(row);
  }
  save_counts_log(csv, path);
}

void require_sensors(const Model<double>& m, const char* where) {
  int wired = 0;
  for (const auto& b : m.branches)
    for (const auto& s : b.sensors) wired += device::channel_valid(s.channel);
  if (wired == 0)
    value_error(where, "model " + m.name +
                           " has no sensors wired (no joint has an A/D channel); use a device model "
                           "such as rsi-nominal");
}

LogObject simulate(const ModelObject& o, int poses, bool fixture, double noise_counts, int samples_averaged,
                   bool quantise, std::uint64_t seed, int hold, int move) {
  require_sensors(o.model, "simulate");
  if ((poses > 0) == fixture) value_error("simulate", "give one of poses=N (N > 0) or fixture=True");
  if (!(noise_counts >= 0 && noise_counts <= 1000)) value_error("simulate", "noise_counts must be in 0..1000");
  if (samples_averaged < 1) value_error("simulate", "samples_averaged must be at least 1");
  sim::SensorOptions so;
  so.noise_counts = noise_counts;
  so.samples_averaged = samples_averaged;
  so.quantise = quantise;
  if (hold > 0) {
    if (fixture) value_error("simulate", "hold makes a recording of random poses, not of the fixture");
    if (move < 0) value_error("simulate", "move must be >= 0");
    so.samples_averaged = 1;
    const std::vector<device::Frame> frames = calibration::simulate_recording(o.model, poses, hold, move, so, seed);
    return log_of(frames, std::vector<const std::array<double, 6>*>(frames.size(), nullptr));
  }
  const std::vector<calibration::SimulatedPose> sim =
      fixture ? calibration::simulate_fixture_poses(o.model, so, seed)
              : calibration::simulate_random_poses(o.model, poses, so, seed);
  std::vector<device::Frame> frames;
  std::vector<const std::array<double, 6>*> fix;
  const py::ssize_t N = py::ssize_t(sim.size());
  py::array_t<double> q({N, py::ssize_t(3), py::ssize_t(3)}), T({N, py::ssize_t(4), py::ssize_t(4)});
  for (py::ssize_t n = 0; n < N; ++n) {
    device::Frame f = sim[n].frame;
    f.t_mono_ns = std::int64_t(n) * 1000000000;  // one pose a second, as `parakin simulate` writes them
    frames.push_back(f);
    fix.push_back(sim[n].has_fixture ? &sim[n].fixture : nullptr);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) q.mutable_at(n, i, j) = sim[n].q[i][j];
    write_pose(sim[n].T_0P, T.mutable_data(n));
  }
  LogObject log = log_of(frames, fix);
  log.joints = q;
  log.poses = T;
  return log;
}

// --- the estimator ----------------------------------------------------------------------

/// Every field of an Estimate (and its Health), by name: the one list both the single-step
/// dict and the batch columns are made from.
template <class Sink>
void estimate_fields(const estimation::Estimate<double>& e, Sink& s) {
  s("flags", e.flags);
  s("t_ns", e.t_ns);
  s("T_0E", e.T_0E);
  s("v_0", e.v_0);
  s("w_0", e.w_0);
  s("buttons", e.buttons);
  s("modes", e.modes);
  s("isolated_channel", e.isolated_channel);
  s("fresh", e.fresh);
  s("mode", e.health.mode);
  s("status", e.health.status);
  s("reason", e.health.reason);
  s("latched_channels", e.health.latched_channels);
  s("suspect_branch", e.health.suspect_branch);
  s("position_sigma", e.health.position_sigma);
  s("detected", e.health.detected);
  s("statistic", e.health.statistic);
  s("conditioning", e.health.conditioning);
}

/// A field's values flattened, with its shape and kind (the NumPy dtype it becomes).
struct Column {
  enum Kind { real, integer, boolean, code } kind = real;
  std::vector<py::ssize_t> shape;
  std::vector<double> values;
  const char* (*name)(std::uint8_t) = nullptr;  ///< a code's name (an enum's to_string)
};

/// Collects fields row by row into columns (no Python calls: runs without the GIL).
struct ColumnSink {
  std::vector<std::pair<const char*, Column>> columns;
  std::size_t k = 0;

  Column& next(const char* name, Column::Kind kind, std::vector<py::ssize_t> shape) {
    if (k == columns.size()) columns.push_back({name, Column{kind, std::move(shape), {}}});
    return columns[k++].second;
  }
  template <class T>
  void operator()(const char* name, const T& v) {
    if constexpr (std::is_enum_v<T>) {
      Column& c = next(name, Column::code, {});
      c.name = [](std::uint8_t code) { return to_string(T(code)); };
      c.values.push_back(double(v));
    } else if constexpr (std::is_same_v<T, bool>) {
      next(name, Column::boolean, {}).values.push_back(v);
    } else if constexpr (std::is_arithmetic_v<T>) {
      next(name, std::is_integral_v<T> ? Column::integer : Column::real, {}).values.push_back(double(v));
    } else if constexpr (std::is_same_v<T, Transform<double>>) {
      std::vector<double>& out = next(name, Column::real, {4, 4}).values;
      const std::size_t at = out.size();
      out.resize(at + 16);
      write_pose(v, out.data() + at);
    } else {  // a fixed-size Eigen matrix, row-major
      std::vector<double>& out =
          next(name, Column::real,
               v.cols() == 1 ? std::vector<py::ssize_t>{v.rows()} : std::vector<py::ssize_t>{v.rows(), v.cols()})
              .values;
      for (int r = 0; r < v.rows(); ++r)
        for (int c = 0; c < v.cols(); ++c) out.push_back(v(r, c));
    }
  }
  void end_row() { k = 0; }

  /// The columns as arrays of shape (N,) + the field's shape; `single`: one row, squeezed.
  py::dict arrays(py::ssize_t N, bool single) const {
    py::dict d;
    for (const auto& [name, c] : columns) {
      std::vector<py::ssize_t> shape{N};
      shape.insert(shape.end(), c.shape.begin(), c.shape.end());
      py::object a;
      switch (c.kind) {
        case Column::real: {
          py::array_t<double> x(shape);
          std::copy(c.values.begin(), c.values.end(), x.mutable_data());
          a = x;
          break;
        }
        case Column::integer: {
          py::array_t<std::int64_t> x(shape);
          for (std::size_t i = 0; i < c.values.size(); ++i) x.mutable_data()[i] = std::int64_t(c.values[i]);
          a = x;
          break;
        }
        case Column::boolean: {
          py::array_t<bool> x(shape);
          for (std::size_t i = 0; i < c.values.size(); ++i) x.mutable_data()[i] = c.values[i] != 0;
          a = x;
          break;
        }
        case Column::code: {
          py::array_t<std::uint8_t> x(shape);
          for (std::size_t i = 0; i < c.values.size(); ++i) x.mutable_data()[i] = std::uint8_t(c.values[i]);
          a = x;
          break;
        }
      }
      if (single && c.kind == Column::code)
        a = py::str(c.name(std::uint8_t(c.values[0])));
      else if (single)
        a = c.shape.empty() ? a.attr("item")(0) : a.attr("__getitem__")(0);
      d[name] = a;
    }
    return d;
  }
};

/// The estimator with the model state it runs on (EstimatorModel, kept alive here).
struct EstimatorObject {
  estimation::Settings settings;
  std::unique_ptr<estimation::EstimatorModel<double>> model;
  std::unique_ptr<estimation::Estimator<double>> estimator;

  template <class M>
  EstimatorObject(const M& m, const estimation::Settings& s) : settings(s) {
    const std::string why = estimation::invalid_reason(s);
    if (!why.empty()) value_error("Estimator: settings", why);
    model = std::make_unique<estimation::EstimatorModel<double>>(m, s);
    estimator = std::make_unique<estimation::Estimator<double>>(s);
    estimator->set_model(model.get());
  }
};

py::dict one(const estimation::Estimate<double>& e) {
  ColumnSink sink;
  estimate_fields(e, sink);
  return sink.arrays(1, true);
}

py::dict run(EstimatorObject& o, const LogObject& log) {
  const std::vector<device::Frame> frames = frames_of(log, "Estimator.run");
  ColumnSink sink;
  {
    py::gil_scoped_release release;
    for (const device::Frame& f : frames) {
      estimate_fields(o.estimator->step(f), sink);
      sink.end_row();
    }
  }
  if (frames.empty()) {
    estimation::Estimate<double> blank;
    ColumnSink shapes;
    estimate_fields(blank, shapes);
    for (auto& [name, c] : shapes.columns) c.values.clear();
    return shapes.arrays(0, false);
  }
  return sink.arrays(py::ssize_t(frames.size()), false);
}

LogObject log_from_arrays(const py::object& counts, const py::object& t_s, const py::object& status,
                          const py::object& fixture) {
  LogObject log;
  log.counts = counts;
  log.t_s = t_s;
  log.status = status;
  log.fixture = fixture;
  log.joints = py::none();
  log.poses = py::none();
  frames_of(log, "Log");  // checks shapes and values now
  if (!fixture.is_none()) {
    const Array f = as_array(fixture, {-1, 6}, "Log: fixture");
    if (f.shape(0) != Array::ensure(counts).shape(0)) value_error("Log: fixture", "expected one row per counts row");
  }
  return log;
}

}  // namespace

void bind_estimation(py::module_& m) {
  py::class_<LogObject>(m, "Log", R"doc(
A counts log, a recording or simulated data as NumPy arrays, N rows (samples or poses):
counts (N, 32) float64 by A/D channel (NaN where missing), status (N, 32) uint8 (0 missing,
1 ok, 2 stale, 3 out of range), t_s (N,) seconds, fixture (N, 6) x y z thx thy thz or None,
and for simulated poses the truth: joints (N, 3, 3) and poses (N, 4, 4) T_0P.)doc")
      .def(py::init(&log_from_arrays), py::arg("counts"), py::arg("t_s") = py::none(), py::arg("status") = py::none(),
           py::arg("fixture") = py::none(),
           "A log from arrays: status None means ok where counts are finite, missing where NaN; t_s None: 1 kHz.")
      .def_readonly("counts", &LogObject::counts, "(N, 32) float64: counts by A/D channel, NaN where missing.")
      .def_readonly("status", &LogObject::status, "(N, 32) uint8: 0 missing, 1 ok, 2 stale, 3 out of range.")
      .def_readonly("t_s", &LogObject::t_s, "(N,) float64: sample time, s (NaN: the log has none).")
      .def_readonly("fixture", &LogObject::fixture,
                    "(N, 6) fixture poses x y z thx thy thz (model unit, rad), or None.")
      .def_readonly("joints", &LogObject::joints, "(N, 3, 3) true joint values of simulated poses, or None.")
      .def_readonly("poses", &LogObject::poses, "(N, 4, 4) true T_0P of simulated poses, or None.")
      .def_readonly("rate_hz", &LogObject::rate_hz, "A recording's rate (Hz), 0 if unknown.")
      .def_readonly("warning", &LogObject::warning, "What ended a recording's read early ('' if nothing).")
      .def("save", &save_log, py::arg("path"),
           "Writes the log as a counts-log CSV (io/counts_log.hpp) atomically. Raises CountsLogError.")
      .def(
          "__len__", [](const LogObject& l) { return Array::ensure(l.counts).shape(0); }, "N, the number of rows.")
      .def("__repr__", [](const LogObject& l) {
        return "<parakin.Log " + std::to_string(Array::ensure(l.counts).shape(0)) + " rows>";
      });

  m.def("load_log", &load_log, py::arg("path"),
        "Reads an hcd recording (docs/protocol.md) or a counts-log CSV (told apart by the recording magic) into a "
        "Log. Raises CountsLogError for a malformed CSV, RuntimeError for an unreadable recording.");

  m.def("simulate", &simulate, py::arg("model"), py::arg("poses") = 0, py::arg("fixture") = false,
        py::arg("noise_counts") = 0.7, py::arg("samples_averaged") = 20, py::arg("quantise") = true,
        py::arg("seed") = 1, py::arg("hold") = 0, py::arg("move") = 25, R"doc(
Simulated calibration data from a known device, as `parakin simulate` makes it: `poses`
random reachable poses, or the reachable fixture poses of thesis Table 5.2 (fixture=True),
each a frame of counts averaged over samples_averaged samples of noise_counts noise (counts,
one sigma), quantised; with hold > 0 a raw recording instead (each pose held for `hold`
samples, `move` samples between). Deterministic for a seed. Returns a Log with the truth.)doc");

  m.def(
      "counts_from_joints",
      [](const ModelObject& o, const py::handle& q) {
        const Array a = as_array(q, {-1, 3, 3}, "counts_from_joints: q");
        const py::ssize_t N = a.shape(0);
        py::array_t<double> out({N, channels});
        for (py::ssize_t n = 0; n < N; ++n) {
          std::array<double, device::max_channels> c;
          c.fill(nan);
          Joints<double> qq;
          for (int i = 0; i < 3; ++i) qq[i] = Vector3<double>(a.data(n, i, 0));
          device::counts_from_joints(o.model, qq, c);
          std::copy(c.begin(), c.end(), out.mutable_data(n));
        }
        return out;
      },
      py::arg("model"), py::arg("q"),
      "The exact (noise-free, unquantised) counts (N, 32) the model's sensors read at joint values q (N, 3, 3) "
      "(eq. D.1 inverted); NaN on channels without a sensor.");

  using estimation::Settings;
  py::class_<Settings>(m, "Settings", R"doc(
The estimation pipeline's configuration, in the units a user gives it (metres, radians,
counts), as hcd's configuration file fills it (docs/estimation.md). Settings(noise_counts=1.0, ...)
sets any attribute by keyword.)doc")
      .def(py::init([](const py::kwargs& kw) {
             auto s = std::make_unique<Settings>();
             py::object o = py::cast(s.get(), py::return_value_policy::reference);
             for (const auto& item : kw) o.attr(item.first) = item.second;
             return s;
           }),
           "Defaults, with any attribute set by keyword.")
      .def_readwrite("filter_window", &Settings::filter_window, "Moving average over this many samples, 1..32.")
      .def_readwrite("monitor", &Settings::monitor, "Run the fault monitor (off: only the span check per channel).")
      .def_readwrite("noise_counts", &Settings::noise_counts, "The sensors' noise, counts (one sigma per sample).")
      .def_readwrite("false_alarm", &Settings::false_alarm, "The monitor's per-sample false-alarm probability.")
      .def_readwrite("edge_sigma_m", &Settings::edge_sigma_m, "Model error of a platform edge closure, m.")
      .def_readwrite("rest_pose", &Settings::rest_pose, "The platform at rest: x y z (m), roll pitch yaw (rad).")
      .def_readwrite("near_uncertainty", &Settings::near_uncertainty,
                     "Flag near_uncertainty when the conditioning index falls below this.")
      .def_readwrite("near_uncertainty_clear", &Settings::near_uncertainty_clear, "... and clear it above this.")
      .def_readwrite("mode_ambiguity_m", &Settings::mode_ambiguity_m, "Another assembly mode this near (m): ambiguous.")
      .def_readwrite("hold_cycles", &Settings::hold_cycles,
                     "Cycles without a pose after which the held one is invalid.")
      .def_readwrite("deadman_button", &Settings::deadman_button, "Button bit whose release freezes the pose; -1 none.")
      .def_property(
          "layout",
          [](const Settings& s) -> py::object {
            if (s.layout_in_use) return py::none();
            return py::str(sensed_pattern(s.layout));
          },
          [](Settings& s, const py::object& v) {
            s.layout_in_use = v.is_none();
            if (!v.is_none()) s.layout = as_sensed<3>(v, "Settings.layout");
          },
          "The layout whose conditioning sets near_uncertainty: None for the readings in use, else a fixed pattern "
          "such as '111/000/...'.")
      .def_property(
          "span",
          [](const Settings& s) { return py::make_tuple(s.span.converter_max, s.span.pot_low, s.span.pot_high); },
          [](Settings& s, const std::array<double, 3>& v) {
            s.span = {v[0], v[1], v[2]};
          },
          "(converter_max, pot_low, pot_high), counts.")
      .def_property(
          "button_channels", [](const Settings& s) { return s.buttons.channel; },
          [](Settings& s, const std::array<int, device::ButtonMap::count>& v) { s.buttons.channel = v; },
          "The five switches' A/D channels (-1: not wired).")
      .def_property(
          "button_threshold", [](const Settings& s) { return s.buttons.threshold; },
          [](Settings& s, double v) { s.buttons.threshold = v; }, "A switch is pressed above this reading, counts.")
      .def("__repr__", [](const Settings& s) {
        return "<parakin.Settings filter_window=" + std::to_string(s.filter_window) +
               " noise_counts=" + std::to_string(s.noise_counts) + ">";
      });

  py::class_<EstimatorObject>(m, "Estimator", R"doc(
The estimation pipeline hcd runs (docs/estimation.md): fault monitor, moving average, counts
to angles, FDP with assembly-mode tracking, conditioning, pose and velocity of the handle frame
E in F0 (model unit), flags as on the wire. step() takes one sample, run() N of them.
Each estimate has: flags, t_ns, T_0E (4, 4), v_0 (3,) model unit/s, w_0 (3,) rad/s, buttons,
modes, isolated_channel, fresh, mode (FAULT_MODES), status (FAULT_STATUSES), reason
(FAULT_REASONS), latched_channels, suspect_branch, position_sigma (m), detected, statistic,
conditioning.)doc")
      .def(py::init([](const ModelObject& o, const Settings& s) { return new EstimatorObject(o.model, s); }),
           py::arg("model"), py::arg("settings") = Settings{}, "An estimator on a three-branch model with sensors.")
      .def(py::init([](const FourModelObject& o, const Settings& s) { return new EstimatorObject(o.model, s); }),
           py::arg("model"), py::arg("settings") = Settings{}, "An estimator on the 3-4 form (no monitor).")
      .def(
          "step",
          [](EstimatorObject& o, const py::handle& counts, double t_s, const py::object& status) {
            LogObject log;
            log.counts = as_array(counts, {channels}, "Estimator.step: counts").attr("reshape")(1, channels);
            log.t_s = py::array_t<double>(1, &t_s);
            log.status = status.is_none() ? py::object(py::none())
                                          : py::object(py::array::ensure(status).attr("reshape")(1, channels));
            log.fixture = py::none();
            const std::vector<device::Frame> f = frames_of(log, "Estimator.step");
            return one(o.estimator->step(f[0]));
          },
          py::arg("counts"), py::arg("t_s") = 0.0, py::arg("status") = py::none(),
          "One cycle on a sample: counts (32,) by channel (NaN: missing), its time t_s. Returns the estimate (dict).")
      .def(
          "hold", [](EstimatorObject& o) { return one(o.estimator->hold()); },
          "One cycle without a sample: the last pose held. Returns the estimate (dict).")
      .def("run", &run, py::arg("log"),
           "step() over every row of a Log, without the GIL: a dict of arrays, each (N,) + the field's shape "
           "(integers int64, codes uint8, flags as bits of stream flag).")
      .def(
          "reset", [](EstimatorObject& o) { o.estimator->reset(); },
          "Forgets the filters, the tracked assembly mode and the monitor's latched faults.")
      .def_property_readonly(
          "filtered_counts",
          [](const EstimatorObject& o) {
            py::array_t<double> out({4, 3});
            for (int i = 0; i < 4; ++i)
              for (int j = 0; j < 3; ++j) out.mutable_at(i, j) = o.estimator->filtered_counts()[i][j];
            return out;
          },
          "(4, 3): the moving-averaged counts of each joint's sensor in the latest step (NaN: not ok).")
      .def_property_readonly(
          "settings", [](const EstimatorObject& o) { return o.settings; }, "The settings (a copy).");

  m.attr("FAULT_MODES") = py::make_tuple("nominal", "degraded", "lost");
  m.attr("FAULT_STATUSES") =
      py::make_tuple("consistent", "fault_detected", "fault_isolated", "geometrically_insensitive",
                     "two_faults_one_branch", "two_branches", "too_many_faults", "unknown_pose");
  m.attr("FAULT_REASONS") =
      py::make_tuple("none", "consistency", "sequential", "missing", "out_of_span", "frozen", "jump");
  py::dict flags;
  flags["pose_valid"] = stream::flag::pose_valid;
  flags["degraded"] = stream::flag::degraded;
  flags["fault_detected"] = stream::flag::fault_detected;
  flags["ambiguous_mode"] = stream::flag::ambiguous_mode;
  flags["near_uncertainty"] = stream::flag::near_uncertainty;
  flags["stale_input"] = stream::flag::stale_input;
  flags["pose_frozen"] = stream::flag::pose_frozen;
  m.attr("FLAGS") = flags;
}

}  // namespace parakin::python
