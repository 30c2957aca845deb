// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What every parakin subcommand shares: error kinds, exit codes, model selection, and the
// registration hook. Each subcommand lives in its own file and is added to the app by an
// add_*_commands() function called from main.cpp.

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "numbers.hpp"
#include "parakin/io/model_file.hpp"
#include "parakin/model/model.hpp"

namespace parakin::cli {

constexpr int exit_incomplete = 1;  ///< ran, but the answer is not usable (calibration did not converge, ...)
constexpr int exit_bad = 2;

/// Bad arguments, unknown model, unreadable input file: one line on stderr, exit 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Newlines folded into spaces, trailing spaces dropped: error messages stay one line.
std::string one_line(std::string s);

/// Flushes stdout: a UsageError naming the reason (strerror) when it cannot be written.
void flush_stdout();

/// Shows each option's default in --help (the value it starts with), for every option of
/// `app` and its subcommands that is not a flag and whose description does not say it.
void show_defaults(CLI::App& app);

/// --model NAME | --model-file FILE, exactly one.
struct ModelChoice {
  std::string name, file;
};
void add_model_options(CLI::App* cmd, ModelChoice& c);
/// The chosen model; UsageError naming `command` when none or both were given.
Model<double> load_model(const ModelChoice& c, const std::string& command);
/// The same, for commands that also take a four-branch (3-4 form) model file.
AnyModel load_any_model(const ModelChoice& c, const std::string& command);

/// A subcommand and what runs it once the command line has been parsed.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using Subcommands = std::vector<Subcommand>;

/// fdp, ik, model (kinematics.cpp).
void add_kinematics_commands(CLI::App& app, Subcommands& out);
/// monitor (monitor.cpp).
void add_monitor_commands(CLI::App& app, Subcommands& out);

/// calibrate, simulate, capture (calibrate.cpp); only where Ceres is installed.
void add_calibration_commands(CLI::App& app, Subcommands& out);

/// screws, survey (screws.cpp).
void add_screw_commands(CLI::App& app, Subcommands& out);

}  // namespace parakin::cli
