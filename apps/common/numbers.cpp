// SPDX-License-Identifier: BSD-3-Clause
#include "numbers.hpp"

#include <cerrno>
#include <cfloat>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace parakin::cli {
namespace {

bool digit(char c) { return c >= '0' && c <= '9'; }

/// [+-] digits [. digits] [(e|E) [+-] digits], with at least one digit before the exponent.
bool decimal_syntax(const std::string& s) {
  std::size_t i = 0, n = s.size();
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t mantissa_digits = 0;
  while (i < n && digit(s[i])) ++i, ++mantissa_digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && digit(s[i])) ++i, ++mantissa_digits;
  }
  if (mantissa_digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exponent_digits = 0;
    while (i < n && digit(s[i])) ++i, ++exponent_digits;
    if (exponent_digits == 0) return false;
  }
  return i == n;
}

std::string quoted(const std::string& s) { return "(\"" + s + "\")"; }

std::string range_text(double lo, double hi) {
  if (hi >= DBL_MAX) return ">= " + show_number(lo);
  if (lo <= -DBL_MAX) return "<= " + show_number(hi);
  return "in [" + show_number(lo) + ", " + show_number(hi) + "]";
}

}  // namespace

double parse_real(const std::string& text) {
  if (!decimal_syntax(text)) throw std::invalid_argument("not a number " + quoted(text));
  errno = 0;
  const double x = std::strtod(text.c_str(), nullptr);
  if (!std::isfinite(x) || (errno == ERANGE && std::fabs(x) > 1))
    throw std::invalid_argument("not a number " + quoted(text) + ": beyond a double's range");
  return x;
}

double parse_real(const std::string& text, double lo, double hi) {
  const double x = parse_real(text);
  if (!(x >= lo && x <= hi)) throw std::invalid_argument(show_number(x) + " not " + range_text(lo, hi));
  return x;
}

long long parse_integer(const std::string& text, long long lo, long long hi) {
  std::size_t i = text.empty() || (text[0] != '+' && text[0] != '-') ? 0 : 1;
  bool digits = i < text.size();
  for (; i < text.size(); ++i) digits = digits && digit(text[i]);
  if (!digits) throw std::invalid_argument("not an integer " + quoted(text));
  errno = 0;
  const long long x = std::strtoll(text.c_str(), nullptr, 10);
  if (errno == ERANGE || x < lo || x > hi)
    throw std::invalid_argument((errno == ERANGE ? text : std::to_string(x)) + " not in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  return x;
}

std::string show_number(double x) {
  char b[40];
  if (x == std::floor(x) && std::fabs(x) < 1e15) {  // whole numbers in full: 10000, not 1e+04
    std::snprintf(b, sizeof b, "%.0f", x);
    return b;
  }
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(b, sizeof b, "%.*g", digits, x);
    if (std::strtod(b, nullptr) == x) break;
  }
  return b;
}

namespace {

CLI::Validator checked(std::function<void(const std::string&)> parse, std::string description) {
  return CLI::Validator(
      [parse](std::string& text) -> std::string {
        try {
          parse(text);
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
        return {};
      },
      std::move(description));
}

}  // namespace

CLI::Validator real_in(double lo, double hi) {
  return checked([=](const std::string& t) { parse_real(t, lo, hi); }, "X " + range_text(lo, hi));
}

CLI::Validator integer_in(long long lo, long long hi) {
  return checked([=](const std::string& t) { parse_integer(t, lo, hi); },
                 "N in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

const CLI::Validator finite_non_negative = real_in(0, DBL_MAX);

void require_decimal_numbers(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    const std::string type = opt->get_type_name();
    if (type.rfind("FLOAT", 0) == 0)
      opt->check(checked([](const std::string& t) { parse_real(t); }, ""));
    else if (type.rfind("INT", 0) == 0)
      opt->check(checked([](const std::string& t) { parse_integer(t, LLONG_MIN, LLONG_MAX); }, ""));
    else if (type.rfind("UINT", 0) == 0)
      opt->check(checked([](const std::string& t) { parse_integer(t, 0, LLONG_MAX); }, ""));
  }
  for (CLI::App* sub : app.get_subcommands({})) require_decimal_numbers(*sub);
}

}  // namespace parakin::cli
