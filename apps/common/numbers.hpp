// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The numbers of parakin's and hcd's command lines and hcd's config file: decimal text as a
// person writes it, checked for range, and ranges shown readably. One parser for both tools.

#include <string>

#include <CLI/CLI.hpp>

namespace parakin::cli {

/// A decimal number: optional sign, digits with an optional fraction, optional exponent.
/// Refuses the empty string, NaN, infinity, hex, spaces, trailing characters and values
/// beyond a double's range. Throws std::invalid_argument: `not a number ("0x10")`.
double parse_real(const std::string& text);
/// The same, and within [lo, hi]: otherwise `5e+10 not in [1, 10000]`.
double parse_real(const std::string& text, double lo, double hi);
/// A decimal integer (optional sign, digits only) within [lo, hi]: `not an integer ("1.5")`,
/// `99 not in [1, 32]`. Throws std::invalid_argument.
long long parse_integer(const std::string& text, long long lo, long long hi);

/// The shortest decimal that reads back to x (`1e+308`, `0.1`, `10000`).
std::string show_number(double x);

/// CLI11 checks with the messages above. A bound of +-DBL_MAX is left out of the range's
/// description ("X >= 0").
CLI::Validator real_in(double lo, double hi);
CLI::Validator integer_in(long long lo, long long hi);
/// A finite number >= 0.
extern const CLI::Validator finite_non_negative;

/// Adds the decimal check to every numeric option of `app` and its subcommands (CLI11 type
/// names INT, UINT, FLOAT), whatever other checks they have.
void require_decimal_numbers(CLI::App& app);

}  // namespace parakin::cli
