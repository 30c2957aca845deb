// SPDX-License-Identifier: BSD-3-Clause
// Model files (YAML): reader, writer and atomic save. Format: docs/model-file.md.

#include "parakin/io/model_file.hpp"
#include "parakin/device/frame.hpp"
#include "parakin/io/atomic_file.hpp"
#include "parakin/io/yaml_document.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace parakin {

namespace {

std::string make_message(const std::string& source, int line, const std::string& key, const std::string& reason) {
  std::string m = source.empty() ? std::string("<model>") : source;
  if (line > 0) m += ":" + std::to_string(line);
  m += ": ";
  if (!key.empty()) m += key + ": ";
  m += reason;
  // One line, whatever the reason quotes.
  std::replace(m.begin(), m.end(), '\n', ' ');
  return m;
}

// ---------------------------------------------------------------------------------------
// Numbers. Plain YAML 1.2 core-schema decimals and .inf/.nan; nothing locale-dependent.

bool is_decimal(const std::string& s) {
  std::size_t i = 0;
  const std::size_t n = s.size();
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t int_digits = 0, frac_digits = 0;
  while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++int_digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++frac_digits;
  }
  if (int_digits + frac_digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == n;
}

bool is_integer_text(const std::string& s) {
  std::size_t i = (!s.empty() && (s[0] == '-' || s[0] == '+')) ? 1 : 0;
  if (i == s.size()) return false;
  for (; i < s.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  return true;
}

enum class NumberParse { ok, not_a_number, out_of_range };

NumberParse parse_number(const std::string& s, double& out) {
  static const char* const pos_inf[] = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const char* const neg_inf[] = {"-.inf", "-.Inf", "-.INF"};
  static const char* const nan[] = {".nan", ".NaN", ".NAN"};
  for (const char* t : pos_inf)
    if (s == t) return out = std::numeric_limits<double>::infinity(), NumberParse::ok;
  for (const char* t : neg_inf)
    if (s == t) return out = -std::numeric_limits<double>::infinity(), NumberParse::ok;
  for (const char* t : nan)
    if (s == t) return out = std::numeric_limits<double>::quiet_NaN(), NumberParse::ok;
  if (!is_decimal(s)) return NumberParse::not_a_number;
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (*first == '+') ++first;
  const auto r = std::from_chars(first, last, out, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) return NumberParse::out_of_range;
  if (r.ec != std::errc() || r.ptr != last) return NumberParse::not_a_number;
  return NumberParse::ok;
}

/// Shortest decimal that reads back to exactly `x`; .inf / -.inf / .nan otherwise.
std::string format_number(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", c);
          out += buf;
        } else {
          out += ch;  // UTF-8 passes through
        }
    }
  }
  return out + "\"";
}

/// A scalar's text as it may appear in a message: quoted, at most 40 characters.
std::string shown(const std::string& s) { return s.size() <= 40 ? quoted(s) : quoted(s.substr(0, 37) + "..."); }

const char* kind_of(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "an empty value";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      return "a scalar";
    case YAML::NodeType::Undefined:
      return "nothing";
  }
  return "nothing";
}

std::string at(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string at(const std::string& path, std::size_t index) { return path + "[" + std::to_string(index) + "]"; }

// ---------------------------------------------------------------------------------------
// Reader: every check names the key path and the line of the offending node.

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& node, int fallback_line, const std::string& key,
                         const std::string& reason) const {
    throw ModelFileError(source_, line_of(node, fallback_line), key, reason);
  }

  static int line_of(const YAML::Node& node, int fallback_line) {
    if (!node.IsDefined()) return fallback_line;
    const YAML::Mark m = node.Mark();
    return m.is_null() ? fallback_line : m.line + 1;
  }

  /// `node` must be a mapping whose keys are distinct scalars among `allowed`.
  void check_map(const YAML::Node& node, int fallback_line, const std::string& path,
                 std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) fail(node, fallback_line, path, std::string("expected a mapping, got ") + kind_of(node));
    std::vector<std::string> seen;
    for (const auto& kv : node) {
      const int line = line_of(kv.first, line_of(node, fallback_line));
      if (!kv.first.IsScalar()) fail(kv.first, line, path, "a key must be a plain name");
      const std::string& k = kv.first.Scalar();
      if (std::find(seen.begin(), seen.end(), k) != seen.end()) fail(kv.first, line, at(path, k), "duplicate key");
      seen.push_back(k);
      bool known = false;
      for (const char* a : allowed) known = known || k == a;
      if (!known) {
        std::string expected;
        for (const char* a : allowed) expected += (expected.empty() ? "" : ", ") + std::string(a);
        fail(kv.first, line, at(path, k), "unknown key (expected one of: " + expected + ")");
      }
    }
  }

  /// map[key], which must be present and not empty.
  YAML::Node require(const YAML::Node& map, int fallback_line, const std::string& path, const char* key) const {
    const YAML::Node n = map[key];
    if (!n.IsDefined()) fail(map, fallback_line, at(path, key), "missing key");
    return n;
  }

  double number(const YAML::Node& n, int fallback_line, const std::string& path) const {
    if (!n.IsScalar()) fail(n, fallback_line, path, std::string("not a number (got ") + kind_of(n) + ")");
    if (n.Tag() == "!") fail(n, fallback_line, path, "not a number (quoted " + shown(n.Scalar()) + ")");
    if (n.Tag() != "?" && n.Tag() != "tag:yaml.org,2002:float" && n.Tag() != "tag:yaml.org,2002:int")
      fail(n, fallback_line, path, "not a number (tagged " + n.Tag() + ")");
    double x = 0;
    switch (parse_number(n.Scalar(), x)) {
      case NumberParse::ok:
        return x;
      case NumberParse::out_of_range:
        fail(n, fallback_line, path, "number out of range (" + n.Scalar() + ")");
      case NumberParse::not_a_number:
        break;
    }
    fail(n, fallback_line, path, "not a number (" + shown(n.Scalar()) + ")");
  }

  double finite(const YAML::Node& n, int fallback_line, const std::string& path) const {
    const double x = number(n, fallback_line, path);
    if (!std::isfinite(x)) fail(n, fallback_line, path, "non-finite number (" + n.Scalar() + ")");
    return x;
  }

  double finite_key(const YAML::Node& map, int line, const std::string& path, const char* key) const {
    return finite(require(map, line, path, key), line, at(path, key));
  }

  /// A finite number with |x| <= limit (max_model_length, ...).
  double bounded(const YAML::Node& n, int fallback_line, const std::string& path, double limit,
                 const char* what) const {
    const double x = finite(n, fallback_line, path);
    if (!(std::abs(x) <= limit))
      fail(n, fallback_line, path,
           format_number(x) + " is not a plausible " + what + " (|x| <= " + format_number(limit) + ")");
    return x;
  }

  double bounded_key(const YAML::Node& map, int line, const std::string& path, const char* key, double limit,
                     const char* what) const {
    return bounded(require(map, line, path, key), line, at(path, key), limit, what);
  }

  /// A string; a plain (unquoted) scalar that reads as a number is refused (`name: 42`).
  std::string string(const YAML::Node& n, int fallback_line, const std::string& path) const {
    if (!n.IsScalar()) fail(n, fallback_line, path, std::string("expected a string, got ") + kind_of(n));
    double x = 0;
    if (n.Tag() == "?" && parse_number(n.Scalar(), x) != NumberParse::not_a_number)
      fail(n, fallback_line, path, "not a string (the number " + n.Scalar() + "; quote it)");
    return n.Scalar();
  }

  /// A sequence of exactly `count` elements.
  void check_sequence(const YAML::Node& n, int fallback_line, const std::string& path, std::size_t count,
                      const char* what) const {
    if (!n.IsSequence())
      fail(n, fallback_line, path,
           std::string("expected a sequence of ") + std::to_string(count) + " " + what + ", got " + kind_of(n));
    if (n.size() != count)
      fail(n, fallback_line, path,
           "wrong sequence length: expected " + std::to_string(count) + " " + what + ", got " +
               std::to_string(n.size()));
  }

  Vector3<double> vector3(const YAML::Node& n, int fallback_line, const std::string& path) const {
    check_sequence(n, fallback_line, path, 3, "numbers");
    const int line = line_of(n, fallback_line);
    Vector3<double> v;
    for (std::size_t k = 0; k < 3; ++k) v[Eigen::Index(k)] = finite(n[k], line, at(path, k));
    return v;
  }

  /// Three coordinates, each a plausible length.
  Vector3<double> point(const YAML::Node& n, int fallback_line, const std::string& path) const {
    check_sequence(n, fallback_line, path, 3, "numbers");
    const int line = line_of(n, fallback_line);
    Vector3<double> v;
    for (std::size_t k = 0; k < 3; ++k)
      v[Eigen::Index(k)] = bounded(n[k], line, at(path, k), max_model_length, "length");
    return v;
  }

  /// A model of `count` branches (0: three or four, whichever the file has).
  AnyModel model(const YAML::Node& root, std::size_t count) const {
    if (!root.IsDefined() || root.IsNull()) fail(root, 1, "", "empty document (expected a model mapping)");
    if (!root.IsMap()) fail(root, 1, "", std::string("expected a model mapping, got ") + kind_of(root));
    const int line = line_of(root, 1);

    // The version first: a newer file may have keys this reader does not know.
    const YAML::Node v = require(root, line, "", "version");
    if (!v.IsScalar() || v.Tag() == "!" || !is_integer_text(v.Scalar()))
      fail(v, line, "version", "not an integer (" + (v.IsScalar() ? shown(v.Scalar()) : std::string(kind_of(v))) + ")");
    if (v.Scalar() != std::to_string(model_file_version))
      fail(v, line, "version",
           "unsupported version " + v.Scalar() + " (this build reads version " + std::to_string(model_file_version) +
               ")");

    check_map(root, line, "", {"version", "name", "unit", "angle_unit", "branches", "T_PE"});
    AnyModel out;
    Model<double>& m = out.model;
    m.name = string(require(root, line, "", "name"), line, "name");

    const YAML::Node u = require(root, line, "", "unit");
    const std::string unit = string(u, line, "unit");
    if (unit == "inch") {
      m.unit = LengthUnit::inch;
    } else if (unit == "millimetre") {
      m.unit = LengthUnit::millimetre;
    } else if (unit == "metre") {
      m.unit = LengthUnit::metre;
    } else {
      fail(u, line, "unit", "unsupported unit " + shown(unit) + " (expected inch, millimetre or metre)");
    }
    const YAML::Node au = require(root, line, "", "angle_unit");
    const std::string angle_unit = string(au, line, "angle_unit");
    if (angle_unit != "radian")
      fail(au, line, "angle_unit", "unsupported angle unit " + shown(angle_unit) + " (only radian)");

    const YAML::Node bs = require(root, line, "", "branches");
    if (count == 0 && bs.IsSequence() && (bs.size() == 3 || bs.size() == 4)) count = bs.size();
    if (count == 0) {
      if (!bs.IsSequence()) check_sequence(bs, line, "branches", 3, "branches");
      fail(bs, line, "branches",
           "wrong sequence length: expected 3 branches (or 4: the 3-4 form), got " + std::to_string(bs.size()));
    }
    if (bs.IsSequence() && bs.size() != count && (bs.size() == 3 || bs.size() == 4))
      fail(bs, line, "branches",
           "wrong sequence length: expected " + std::to_string(count) + " branches, got " + std::to_string(bs.size()) +
               (bs.size() == 4 ? " (a four-branch 3-4 model, not accepted here)"
                               : " (a three-branch model, not the four-branch 3-4 form)"));
    check_sequence(bs, line, "branches", count, "branches");
    std::vector<Branch<double>> b(count);
    for (std::size_t i = 0; i < count; ++i) {
      b[i] = branch(bs[i], line_of(bs, line), at("branches", i));
      for (std::size_t k = 0; k < i; ++k)
        if (b[k].name == b[i].name)
          fail(bs[i]["name"], line_of(bs[i], line), at(at("branches", i), "name"),
               "duplicate branch " + shown(b[i].name) + " (also branches[" + std::to_string(k) + "])");
    }
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t j = 0; j < 3; ++j)
        for (std::size_t k = 0; k < 3 * i + j; ++k) {
          const int channel = b[i].sensors[j].channel;
          if (channel < 0 || b[k / 3].sensors[k % 3].channel != channel) continue;
          const YAML::Node sensor = bs[i]["sensors"][j];
          fail(sensor["channel"], line_of(sensor, line_of(bs[i], line)),
               at(at(at("branches", i), "sensors"), j) + ".channel",
               "duplicate channel " + std::to_string(channel) + " (also " +
                   at(at(at("branches", k / 3), "sensors"), k % 3) + ")");
        }
    out.four_branch = count == 4;
    // The platform triangle: branches 0, 1, 2, or for the 3-4 form 0 (= 1), 2, 3.
    const std::size_t first = out.four_branch ? 2 : 1;
    if (out.four_branch && b[1].attachment_P != b[0].attachment_P)
      fail(bs[1]["attachment_P"], line, "branches[1].attachment_P",
           "not equal to branches[0].attachment_P (the concurrent branches 0 and 1 of the 3-4 form meet at one "
           "platform point)");
    const Vector3<double>&a0 = b[0].attachment_P, &a1 = b[first].attachment_P, &a2 = b[first + 1].attachment_P;
    const double span = (a1 - a0).cross(a2 - a0).norm();
    const double size = std::max({a0.norm(), a1.norm(), a2.norm(), 1.0});
    const std::string last = at(at("branches", first + 1), "attachment_P");
    if (!(span > 1e-9 * size * size))
      fail(bs[first + 1]["attachment_P"], line, last,
           out.four_branch
               ? "the attachment_P points of branches 0, 2 and 3 are collinear (the platform frame is undefined)"
               : "the three attachment_P points are collinear (the platform frame is undefined)");

    const YAML::Node t = root["T_PE"];
    if (t.IsDefined()) m.T_PE = transform(t, line, "T_PE");
    if (out.four_branch) {
      out.four.name = m.name;
      out.four.unit = m.unit;
      out.four.T_PE = m.T_PE;
      for (int i = 0; i < 4; ++i) out.four.branches[i] = b[i];
    } else {
      for (int i = 0; i < 3; ++i) m.branches[i] = b[i];
    }
    return out;
  }

  Branch<double> branch(const YAML::Node& n, int fallback_line, const std::string& path) const {
    check_map(n, fallback_line, path, {"name", "base", "joints", "centre_3", "attachment_P", "sensors"});
    const int line = line_of(n, fallback_line);
    Branch<double> b;
    const YAML::Node name = require(n, line, path, "name");
    b.name = string(name, line, at(path, "name"));
    if (b.name.empty()) fail(name, line, at(path, "name"), "empty branch name");

    const std::string bp = at(path, "base");
    const YAML::Node base = require(n, line, path, "base");
    check_map(base, line, bp, {"phi", "r_b", "z_b", "alpha_b"});
    const int bl = line_of(base, line);
    b.base.phi = bounded_key(base, bl, bp, "phi", max_model_angle, "angle");
    b.base.r_b = bounded_key(base, bl, bp, "r_b", max_model_length, "length");
    b.base.z_b = bounded_key(base, bl, bp, "z_b", max_model_length, "length");
    b.base.alpha_b = bounded_key(base, bl, bp, "alpha_b", max_model_angle, "angle");

    const std::string jp = at(path, "joints");
    const YAML::Node joints = require(n, line, path, "joints");
    check_sequence(joints, line, jp, 3, "joints");
    for (std::size_t j = 0; j < 3; ++j) b.joints[j] = joint(joints[j], line_of(joints, line), at(jp, j));

    b.centre_3 = point(require(n, line, path, "centre_3"), line, at(path, "centre_3"));
    b.attachment_P = point(require(n, line, path, "attachment_P"), line, at(path, "attachment_P"));

    const YAML::Node sensors = n["sensors"];
    if (sensors.IsDefined()) {
      const std::string sp = at(path, "sensors");
      check_sequence(sensors, line, sp, 3, "sensors");
      for (std::size_t j = 0; j < 3; ++j) b.sensors[j] = sensor(sensors[j], line_of(sensors, line), at(sp, j));
    }
    return b;
  }

  Joint<double> joint(const YAML::Node& n, int fallback_line, const std::string& path) const {
    check_map(n, fallback_line, path, {"type", "theta", "d", "a", "alpha", "beta", "lower", "upper"});
    const int line = line_of(n, fallback_line);
    Joint<double> jt;
    const YAML::Node type = require(n, line, path, "type");
    const std::string t = string(type, line, at(path, "type"));
    if (t == "revolute") {
      jt.type = JointType::revolute;
    } else if (t == "prismatic") {
      jt.type = JointType::prismatic;
    } else {
      fail(type, line, at(path, "type"), "unknown joint type " + shown(t) + " (expected revolute or prismatic)");
    }
    jt.theta = bounded_key(n, line, path, "theta", max_model_angle, "angle");
    jt.d = bounded_key(n, line, path, "d", max_model_length, "length");
    jt.a = bounded_key(n, line, path, "a", max_model_length, "length");
    jt.alpha = bounded_key(n, line, path, "alpha", max_model_angle, "angle");
    if (n["beta"].IsDefined()) jt.beta = bounded(n["beta"], line, at(path, "beta"), max_model_angle, "angle");
    // A limit is finite and plausible for the joint's variable (an angle or a length), or infinite.
    const double limit = jt.type == JointType::revolute ? max_model_angle : max_model_length;
    const char* variable = jt.type == JointType::revolute ? "angle" : "length";
    if (n["lower"].IsDefined()) {
      jt.lower = number(n["lower"], line, at(path, "lower"));
      if (std::isnan(jt.lower) || jt.lower == std::numeric_limits<double>::infinity())
        fail(n["lower"], line, at(path, "lower"),
             "non-finite number (" + n["lower"].Scalar() + "; a lower limit is finite or -.inf)");
    }
    if (n["upper"].IsDefined()) {
      jt.upper = number(n["upper"], line, at(path, "upper"));
      if (std::isnan(jt.upper) || jt.upper == -std::numeric_limits<double>::infinity())
        fail(n["upper"], line, at(path, "upper"),
             "non-finite number (" + n["upper"].Scalar() + "; an upper limit is finite or .inf)");
    }
    for (const char* key : {"lower", "upper"}) {
      const double x = key[0] == 'l' ? jt.lower : jt.upper;
      if (std::isfinite(x) && !(std::abs(x) <= limit))
        fail(n[key], line, at(path, key),
             format_number(x) + " is not a plausible " + variable + " (|x| <= " + format_number(limit) +
                 ", or infinite)");
    }
    if (jt.lower > jt.upper)
      fail(n, line, path,
           "lower limit " + format_number(jt.lower) + " is above upper limit " + format_number(jt.upper));
    return jt;
  }

  Sensor<double> sensor(const YAML::Node& n, int fallback_line, const std::string& path) const {
    check_map(n, fallback_line, path, {"channel", "gain", "offset"});
    const int line = line_of(n, fallback_line);
    Sensor<double> s;
    const YAML::Node ch = require(n, line, path, "channel");
    const std::string cp = at(path, "channel");
    if (!ch.IsScalar() || ch.Tag() == "!" || !is_integer_text(ch.Scalar()))
      fail(ch, line, cp, "not an integer (" + (ch.IsScalar() ? shown(ch.Scalar()) : std::string(kind_of(ch))) + ")");
    long c = 0;
    const std::string& text = ch.Scalar();
    const char* first = text.data() + (text[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(first, text.data() + text.size(), c);
    if (r.ec != std::errc() || c < -1 || c >= device::max_channels)
      fail(ch, line, cp,
           "channel " + text + " out of range (-1 for none, else 0.." + std::to_string(device::max_channels - 1) + ")");
    s.channel = int(c);
    s.gain = bounded_key(n, line, path, "gain", max_sensor_gain, "gain");
    s.offset = bounded_key(n, line, path, "offset", max_model_length, "offset");
    if (s.channel >= 0 && s.gain == 0)
      fail(n["gain"], line, at(path, "gain"), "zero on a wired channel (every reading would be the offset)");
    return s;
  }

  Transform<double> transform(const YAML::Node& n, int fallback_line, const std::string& path) const {
    check_map(n, fallback_line, path, {"position", "rpy", "rotation"});
    const int line = line_of(n, fallback_line);
    Transform<double> T;
    T.p = point(require(n, line, path, "position"), line, at(path, "position"));
    const YAML::Node rpy = n["rpy"], rot = n["rotation"];
    if (rpy.IsDefined() == rot.IsDefined())
      fail(n, line, path, rpy.IsDefined() ? "both rpy and rotation given (give one)" : "missing key rpy or rotation");
    if (rpy.IsDefined()) {
      T.R = rotation_from_rpy(vector3(rpy, line, at(path, "rpy")));
      return T;
    }
    const std::string rp = at(path, "rotation");
    check_sequence(rot, line, rp, 3, "rows");
    for (std::size_t r = 0; r < 3; ++r) {
      const Vector3<double> row = vector3(rot[r], line_of(rot, line), at(rp, r));
      T.R.row(Eigen::Index(r)) = row.transpose();
    }
    const double err = (T.R.transpose() * T.R - Matrix3<double>::Identity()).norm();
    if (!(err < 1e-6) || T.R.determinant() < 0)
      fail(rot, line, rp,
           "not a rotation matrix (|R^T R - I| = " + format_number(err) +
               ", det R = " + format_number(T.R.determinant()) + ")");
    return T;
  }

 private:
  std::string source_;
};

}  // namespace

ModelFileError::ModelFileError(std::string source, int line, std::string key, std::string reason)
    : std::runtime_error(make_message(source, line, key, reason)),
      source_(std::move(source)),
      key_(std::move(key)),
      reason_(std::move(reason)),
      line_(line) {}

namespace {

/// The one document of `yaml_text` (a null node for none).
YAML::Node single_document(const std::string& yaml_text, const std::string& source_name) {
  try {
    io::check_single_yaml_document(yaml_text, "one model per file");
  } catch (const io::YamlDocumentError& e) {
    throw ModelFileError(source_name, e.line(), "", e.what());
  }
  return YAML::Load(yaml_text);
}

AnyModel parse_document(const std::string& yaml_text, const std::string& source_name, std::size_t count) {
  YAML::Node root;
  try {
    root = single_document(yaml_text, source_name);
  } catch (const YAML::ParserException& e) {
    throw ModelFileError(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ModelFileError(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "", "YAML error: " + e.msg);
  }
  try {
    return Reader(source_name).model(root, count);
  } catch (const YAML::Exception& e) {  // not expected: every access above is checked
    throw ModelFileError(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "", "YAML error: " + e.msg);
  }
}

std::string read_text(const std::string& path) {
  try {
    return read_regular_file(path, max_model_file_bytes);
  } catch (const std::runtime_error& e) {
    throw ModelFileError(path, 0, "", e.what());
  }
}

}  // namespace

Model<double> parse_model(const std::string& yaml_text, const std::string& source_name) {
  return parse_document(yaml_text, source_name, 3).model;
}
FourBranchModel<double> parse_four_branch_model(const std::string& yaml_text, const std::string& source_name) {
  return parse_document(yaml_text, source_name, 4).four;
}
AnyModel parse_any_model(const std::string& yaml_text, const std::string& source_name) {
  return parse_document(yaml_text, source_name, 0);
}

Model<double> load_model_file(const std::string& path) { return parse_model(read_text(path), path); }
FourBranchModel<double> load_four_branch_model_file(const std::string& path) {
  return parse_four_branch_model(read_text(path), path);
}
AnyModel load_any_model_file(const std::string& path) { return parse_any_model(read_text(path), path); }

namespace {

std::string format_parts(const std::string& name, LengthUnit unit, const Branch<double>* branches, int count,
                         const Transform<double>& T_PE) {
  const auto num = [](double x) { return format_number(x); };
  const auto vec = [&](const Vector3<double>& v) {
    return "[" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + "]";
  };
  std::ostringstream o;
  o << "# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.\n"
    << "# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) "
       "Ry(beta).\n"
    << (count == 4 ? "# The 3-4 form (thesis chapter 4): branches 0 and 1 are concurrent (equal attachment_P).\n" : "")
    << "version: " << model_file_version << "\n"
    << "name: " << quoted(name) << "\n"
    << "unit: " << to_string(unit) << "\n"
    << "angle_unit: radian\n"
    << "branches:\n";
  for (int i = 0; i < count; ++i) {
    const Branch<double>& b = branches[i];
    o << "  - name: " << quoted(b.name) << "\n"
      << "    base: {phi: " << num(b.base.phi) << ", r_b: " << num(b.base.r_b) << ", z_b: " << num(b.base.z_b)
      << ", alpha_b: " << num(b.base.alpha_b) << "}\n"
      << "    joints:\n";
    for (const Joint<double>& j : b.joints) {
      o << "      - {type: " << (j.type == JointType::revolute ? "revolute" : "prismatic")
        << ", theta: " << num(j.theta) << ", d: " << num(j.d) << ", a: " << num(j.a) << ", alpha: " << num(j.alpha)
        << ", beta: " << num(j.beta) << ", lower: " << num(j.lower) << ", upper: " << num(j.upper) << "}\n";
    }
    o << "    centre_3: " << vec(b.centre_3) << "\n"
      << "    attachment_P: " << vec(b.attachment_P) << "\n"
      << "    sensors:\n";
    for (const Sensor<double>& s : b.sensors)
      o << "      - {channel: " << s.channel << ", gain: " << num(s.gain) << ", offset: " << num(s.offset) << "}\n";
  }
  o << "T_PE:\n"
    << "  position: " << vec(T_PE.p) << "\n";
  const Vector3<double> rpy = rpy_from_rotation(T_PE.R) + Vector3<double>::Zero();  // -0 -> 0
  if (rotation_from_rpy(rpy) == T_PE.R) {
    o << "  rpy: " << vec(rpy) << "\n";
  } else {
    o << "  rotation:\n";
    for (int r = 0; r < 3; ++r) o << "    - " << vec(T_PE.R.row(r).transpose()) << "\n";
  }
  return o.str();
}

/// Writes `text` (a model file of `count` branches) atomically, once it reads back.
void save_text(const std::string& text, std::size_t count, const std::string& path) {
  try {
    parse_document(text, path, count);  // never write a file that would not read back
  } catch (const ModelFileError& e) {
    throw ModelFileError(path, 0, e.key(), e.reason() + " (model not saved)");
  }

  try {
    write_file_atomically(path, text);
  } catch (const std::runtime_error& e) {
    throw ModelFileError(path, 0, "", e.what());
  }
}

}  // namespace

std::string format_model(const Model<double>& model) {
  return format_parts(model.name, model.unit, model.branches.data(), 3, model.T_PE);
}
std::string format_model(const FourBranchModel<double>& model) {
  return format_parts(model.name, model.unit, model.branches.data(), 4, model.T_PE);
}

void save_model_file(const Model<double>& model, const std::string& path) { save_text(format_model(model), 3, path); }
void save_model_file(const FourBranchModel<double>& model, const std::string& path) {
  save_text(format_model(model), 4, path);
}

}  // namespace parakin
