// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: model files (include/parakin/io/model_file.hpp, docs/model-file.md) on
// arbitrary text, either form (parse_any_model). The parser either throws a ModelFileError
// of one line naming the input, or gives a model within the documented ranges: lengths and
// offsets within +-max_model_length, angles within +-max_model_angle, gains within
// +-max_sensor_gain and not zero on a wired channel, channels -1..31 and distinct, names
// non-empty and distinct, joint limits ordered (finite and plausible, or infinite), T_PE a
// rotation; for the 3-4 form, branches 0 and 1 share attachment_P. format_model of it reads
// back to a model of the same form that formats to the same text (format -> parse is the
// identity on what the parser accepts).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "parakin/device/frame.hpp"
#include "parakin/io/model_file.hpp"

namespace {

using namespace parakin;

bool within(double x, double limit) { return std::abs(x) <= limit; }
bool point_within(const Vector3<double>& v) {
  return within(v[0], max_model_length) && within(v[1], max_model_length) && within(v[2], max_model_length);
}

void check_branches(const Branch<double>* b, int count) {
  for (int i = 0; i < count; ++i) {
    FUZZ_CHECK(!b[i].name.empty());
    for (int k = 0; k < i; ++k) FUZZ_CHECK(b[k].name != b[i].name);
    FUZZ_CHECK(within(b[i].base.phi, max_model_angle) && within(b[i].base.alpha_b, max_model_angle));
    FUZZ_CHECK(within(b[i].base.r_b, max_model_length) && within(b[i].base.z_b, max_model_length));
    for (const Joint<double>& j : b[i].joints) {
      FUZZ_CHECK(within(j.theta, max_model_angle) && within(j.alpha, max_model_angle) &&
                 within(j.beta, max_model_angle));
      FUZZ_CHECK(within(j.d, max_model_length) && within(j.a, max_model_length));
      const double limit = j.type == JointType::revolute ? max_model_angle : max_model_length;
      FUZZ_CHECK(j.lower <= j.upper);  // no NaN
      FUZZ_CHECK(j.lower == -INFINITY || within(j.lower, limit));
      FUZZ_CHECK(j.upper == INFINITY || within(j.upper, limit));
    }
    FUZZ_CHECK(point_within(b[i].centre_3) && point_within(b[i].attachment_P));
    for (int s = 0; s < 3; ++s) {
      const Sensor<double>& sensor = b[i].sensors[s];
      FUZZ_CHECK(sensor.channel >= -1 && sensor.channel < device::max_channels);
      FUZZ_CHECK(within(sensor.gain, max_sensor_gain) && within(sensor.offset, max_model_length));
      if (sensor.channel < 0) continue;
      FUZZ_CHECK(sensor.gain != 0);
      for (int k = 0; k < 3 * i + s; ++k) FUZZ_CHECK(b[k / 3].sensors[k % 3].channel != sensor.channel);
    }
  }
}

void check_transform(const Transform<double>& T) {
  FUZZ_CHECK(point_within(T.p));
  FUZZ_CHECK((T.R.transpose() * T.R - Matrix3<double>::Identity()).norm() < 1e-6 && T.R.determinant() > 0);
}

/// The model, or false (after checking the error) when the parser refuses the text.
bool parse(const std::string& text, AnyModel& m) {
  try {
    m = parse_any_model(text, "model.yaml");
    return true;
  } catch (const ModelFileError& e) {
    const std::string what = e.what();
    FUZZ_CHECK(what.rfind("model.yaml", 0) == 0 && e.source() == "model.yaml" && e.line() >= 0);
    FUZZ_CHECK(what.find('\n') == std::string::npos);
    return false;
  }
}

std::string format(const AnyModel& m) { return m.four_branch ? format_model(m.four) : format_model(m.model); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  AnyModel m;
  if (!parse(std::string(reinterpret_cast<const char*>(data), size), m)) return 0;
  if (m.four_branch) {
    check_branches(m.four.branches.data(), 4);
    FUZZ_CHECK(m.four.branches[0].attachment_P == m.four.branches[1].attachment_P);
    check_transform(m.four.T_PE);
  } else {
    check_branches(m.model.branches.data(), 3);
    check_transform(m.model.T_PE);
  }
  const std::string text = format(m);
  AnyModel again;
  FUZZ_CHECK(parse(text, again));
  FUZZ_CHECK(again.four_branch == m.four_branch);
  FUZZ_CHECK(format(again) == text);
  return 0;
}
