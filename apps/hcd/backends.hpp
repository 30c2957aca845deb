// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// Building hcd's parts from its configuration (setup time: allocates, throws ConfigError or
/// std::runtime_error with a one-line message).

#include <memory>
#include <string>

#include "config.hpp"
#include "loop.hpp"
#include "parakin/device/source.hpp"
#ifdef PARAKIN_HAVE_CANOPEN
#include "parakin/drivers/canopen.hpp"
#endif

namespace parakin::hcd {

/// The model the config names (model_file, else the built-in `model`), ready for the loop.
std::unique_ptr<ModelState> load_model_state(const Config& c);

/// The switches' channels and threshold.
device::ButtonMap button_map(const Config& c);

/// The configured backend. `rate_hz` is the loop's rate: the configured one, or for replay
/// replay_rate / the recorded rate. `log` gets one line per notice (a torn replay file).
std::unique_ptr<device::Source> make_source(const Config& c, const ModelState& model, double& rate_hz,
                                            std::string& log);

// --- canopen backend ---
#ifdef PARAKIN_HAVE_CANOPEN
/// The canopen backend's options from the `canopen:` section and can_if, rate.
drivers::CanOpenOptions canopen_options(const Config& c);
#endif
// --- end canopen ---

/// The most a tare may move a joint's zero (rad; a prismatic joint: model unit): farther, the
/// device is not at its rest pose, or the sensor needs a calibration, not a re-homing.
inline constexpr double max_tare_rad = 0.2;
/// The most a filtered reading may change while a tare averages (counts): the device is held still.
inline constexpr double max_tare_motion_counts = 3;

/// Re-homing (tare) at the configured rest pose: `current` with each sensor's offset set so
/// that the filtered counts `at_rest`, read with the device held at its rest pose, give the
/// rest pose's joint values (eq. D.1 solved for the offset). Throws std::runtime_error if a
/// reading is missing, the rest pose is out of reach, or a joint reads more than
/// max_tare_rad from its rest value.
std::unique_ptr<ModelState> tared_model(const Config& c, const ModelState& current, const SensorCounts& at_rest);

/// The estimation pipeline's settings from the configuration (the keys docs/hcd.md lists
/// under "Estimation").
estimation::Settings estimation_settings(const Config& c);
LoopOptions loop_options(const Config& c, double rate_hz);

/// hcd --export-csv: a recording to the counts-log CSV (time_s from the first frame, every
/// channel that was ever ok), written atomically. A torn or corrupt recording exports its
/// good prefix and returns the reason ("" otherwise). Throws std::runtime_error.
std::string export_csv(const std::string& recording, const std::string& csv);

}  // namespace parakin::hcd
