// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Umbrella header of parakin::core: every public header of the Eigen-only layers
/// (core, geometry, model, kinematics, screw, device, sim, stream, fault). Model files (parakin/io/) need parakin::io
/// and yaml-cpp and are not included here. The ctest `umbrella_header_complete` fails when a header under those
/// directories is missing from this list.

#include "parakin/core/scalar.hpp"
#include "parakin/core/sincos.hpp"
#include "parakin/core/static_vector.hpp"

#include "parakin/geometry/curve.hpp"
#include "parakin/geometry/intersect.hpp"
#include "parakin/geometry/polynomial.hpp"
#include "parakin/geometry/three_curves.hpp"
#include "parakin/geometry/transform.hpp"

#include "parakin/model/builtin.hpp"
#include "parakin/model/four_branch.hpp"
#include "parakin/model/model.hpp"

#include "parakin/kinematics/fdp.hpp"
#include "parakin/kinematics/fdp_four.hpp"
#include "parakin/kinematics/forward.hpp"
#include "parakin/kinematics/inverse.hpp"
#include "parakin/kinematics/locus.hpp"
#include "parakin/kinematics/mode_tracking.hpp"
#include "parakin/kinematics/newton.hpp"
#include "parakin/kinematics/solution.hpp"

#include "parakin/screw/branch_screws.hpp"
#include "parakin/screw/cases.hpp"
#include "parakin/screw/four_branch_wrenches.hpp"
#include "parakin/screw/screw.hpp"
#include "parakin/screw/survey.hpp"
#include "parakin/screw/velocity.hpp"
#include "parakin/screw/wrench_system.hpp"

#include "parakin/device/clock.hpp"
#include "parakin/device/frame.hpp"
#include "parakin/device/source.hpp"

#include "parakin/sim/device.hpp"
#include "parakin/sim/random.hpp"
#include "parakin/sim/workspace.hpp"

#include "parakin/stream/client.hpp"
#include "parakin/stream/packet.hpp"

#include "parakin/fault/checks.hpp"
#include "parakin/fault/chi_square.hpp"
#include "parakin/fault/detection.hpp"
#include "parakin/fault/isolation.hpp"
#include "parakin/fault/monitor.hpp"
#include "parakin/fault/options.hpp"
#include "parakin/fault/parity.hpp"
#include "parakin/fault/pose.hpp"
#include "parakin/fault/thresholds.hpp"
#include "parakin/fault/window.hpp"

/// \namespace parakin
/// The library: models, kinematics, screw theory, fault detection, calibration, model files.
/// \namespace parakin::device
/// The A/D converter as the loop sees it: frames, the channel map, the Source interface.
/// \namespace parakin::sim
/// The simulated device: trajectories, electronics, faults (deterministic for a seed).
/// \namespace parakin::drivers
/// The A/D backends (libraries parakin::driver_sim, driver_replay, driver_socketcan).
/// \namespace parakin::stream
/// hcd's UDP stream: the packets and a receiving client.
/// \namespace parakin::fault
/// The fault monitor: sensor fault detection, isolation and the fault-tolerant pose.
/// \namespace parakin::estimation
/// The estimation pipeline: one A/D sample in, one cycle's estimate out (not in this umbrella).
/// \namespace parakin::calibration
/// Kinematic calibration: parameters, residuals, the solver, experiments (not in this umbrella).
