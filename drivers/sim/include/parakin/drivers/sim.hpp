// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// drivers/sim: the simulated hand controller (parakin/sim/device.hpp) as a device::Source.
/// Paced by the loop: every read() returns at once the next sample, n, taken at simulated
/// time n / rate_hz, so a run is reproducible for a seed whatever the host's timing; the
/// frame's t_mono_ns is that sample time on CLOCK_MONOTONIC, counted from the first read. truth() is the ground truth
/// of the latest frame (for tests and evaluation). Configure (allocates), then read() is
/// real-time safe.

#include <vector>

#include "parakin/device/clock.hpp"
#include "parakin/device/source.hpp"
#include "parakin/sim/device.hpp"

namespace parakin::drivers {

/// The simulated device's configuration (hcd's `sim` keys, docs/hcd.md).
struct SimOptions {
  std::uint64_t seed = 1;                           ///< fixes the trajectory and the noise: one seed, one run
  double rate_hz = 1000;                            ///< sample interval 1 / rate_hz of simulated time
  sim::Workspace workspace = sim::rsi_workspace();  ///< trajectory box (model unit)
  sim::SensorOptions sensors;                       ///< noise, averaging, quantisation, span, switches
  std::vector<sim::Fault> faults;                   ///< injected sensor faults (times in s of simulated time)
  std::vector<sim::ButtonEvent> buttons;            ///< scripted switch presses and releases
  /// The motion: the smooth random trajectory (seeded), or scripted waypoints (none: still
  /// at the workspace centre).
  ///@{
  bool scripted = false;
  std::vector<sim::Trajectory::Waypoint> script;
  ///@}
};

/// The simulated device as a Source (sim.hpp).
/// `Device`: sim::DeviceSimulator (three branches) or sim::FourBranchDeviceSimulator.
template <class Device>
class BasicSimSource final : public device::Source {
 public:
  /// `truth`: the device as it really is (the model the daemon loads, unless a test wants
  /// a mismatch).
  BasicSimSource(const typename Device::Model& truth, const SimOptions& options)
      : options_(options),
        device_(truth,
                options.scripted ? sim::Trajectory(options.workspace, options.script)
                                 : sim::Trajectory(options.workspace, options.seed),
                options.sensors, options.seed ^ 0x9e3779b97f4a7c15ull) {
    for (const sim::Fault& f : options.faults) device_.sensors().add_fault(f);
    for (const sim::ButtonEvent& e : options.buttons) device_.sensors().add_button_event(e);
  }

  device::Pacing pacing() const noexcept override { return device::Pacing::loop; }

  device::ReadStatus read(std::int64_t, device::Frame& out) noexcept override {
    const double t = double(next_) / options_.rate_hz;
    device_.sample(t, next_, out, &truth_);
    if (next_ == 0) start_ns_ = device::monotonic_ns();
    out.t_mono_ns = start_ns_ + std::int64_t(std::llround(t * 1e9));
    ++next_;
    ++counters_.frames;
    return device::ReadStatus::frame;
  }

  device::SourceCounters counters() const noexcept override { return counters_; }
  const char* name() const noexcept override { return "sim"; }

  /// Ground truth (platform pose T_0P in the model unit, exact joints) of the latest frame.
  const typename Device::Truth& truth() const noexcept { return truth_; }
  /// The options it was built with.
  const SimOptions& options() const noexcept { return options_; }

 private:
  SimOptions options_;
  Device device_;
  typename Device::Truth truth_;
  std::uint64_t next_ = 0;
  std::int64_t start_ns_ = 0;
  device::SourceCounters counters_;
};

/// The simulated three-branch device and the simulated 3-4 form.
///@{
using SimSource = BasicSimSource<sim::DeviceSimulator>;
using FourBranchSimSource = BasicSimSource<sim::FourBranchDeviceSimulator>;
///@}

}  // namespace parakin::drivers
