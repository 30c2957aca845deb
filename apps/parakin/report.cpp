// SPDX-License-Identifier: BSD-3-Clause
// The calibration report (report.hpp).

#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "numbers.hpp"

namespace parakin::cli {
namespace {

using namespace parakin::calibration;

const char* const edge_names[3] = {"AB", "BC", "AC"};
const char* const colours[2] = {"#c0392b", "#2471a3"};  // before, after

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

std::string fmt(double x, int precision = 6) {
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}

/// Axis titles and end labels of a plot W x H whose data area is x0..W, 0..H-25.
std::string axes(int W, int H, int x0, const std::string& x_title, const std::string& y_title, const std::string& x_lo,
                 const std::string& x_hi, const std::string& y_lo, const std::string& y_hi) {
  std::ostringstream s;
  const int bottom = H - 25;
  s << "<line x1=\"" << x0 << "\" y1=\"" << bottom << "\" x2=\"" << W << "\" y2=\"" << bottom << "\" stroke=\"#333\"/>"
    << "<line x1=\"" << x0 << "\" y1=\"0\" x2=\"" << x0 << "\" y2=\"" << bottom << "\" stroke=\"#333\"/>"
    << "<text x=\"" << x0 << "\" y=\"" << bottom + 11 << "\" font-size=\"10\">" << escape(x_lo) << "</text>"
    << "<text x=\"" << W - 2 << "\" y=\"" << bottom + 11 << "\" font-size=\"10\" text-anchor=\"end\">" << escape(x_hi)
    << "</text><text class=\"axis-title\" x=\"" << (x0 + W) / 2 << "\" y=\"" << H - 2
    << "\" font-size=\"11\" text-anchor=\"middle\">" << escape(x_title) << "</text>"
    << "<text x=\"" << x0 - 2 << "\" y=\"10\" font-size=\"10\" text-anchor=\"end\">" << escape(y_hi) << "</text>"
    << "<text x=\"" << x0 - 2 << "\" y=\"" << bottom << "\" font-size=\"10\" text-anchor=\"end\">" << escape(y_lo)
    << "</text><text class=\"axis-title\" x=\"12\" y=\"" << bottom / 2 << "\" font-size=\"11\" text-anchor=\"middle\" "
    << "transform=\"rotate(-90 12 " << bottom / 2 << ")\">" << escape(y_title) << "</text>";
  return s.str();
}

/// Distance error per pose of one edge, before and after, as an SVG line plot.
std::string pose_plot(const Result& r, int edge, double limit, const std::string& unit) {
  const int W = 500, H = 225, x0 = 70, bottom = H - 25, n = int(r.errors_before.size());
  std::ostringstream s;
  s << "<svg class=\"plot\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  s << "<line x1=\"" << x0 << "\" y1=\"" << bottom / 2 << "\" x2=\"" << W << "\" y2=\"" << bottom / 2
    << "\" stroke=\"#bbb\"/>";
  s << axes(W, H, x0, "pose (log order)", std::string(edge_names[edge]) + " error (" + unit + ")", "1",
            std::to_string(n), "-" + fmt(limit, 3), "+" + fmt(limit, 3));
  for (int series = 0; series < 2; ++series) {
    const auto& e = series == 0 ? r.errors_before : r.errors_after;
    s << "<polyline fill=\"none\" stroke=\"" << colours[series] << "\" stroke-width=\"1.2\" points=\"";
    for (int k = 0; k < n; ++k) {
      const double x = x0 + (W - x0 - 5) * (n > 1 ? double(k) / (n - 1) : 0.5);
      const double y = bottom / 2.0 - (bottom / 2.0 - 4) * std::clamp(e[std::size_t(k)][edge] / limit, -1.0, 1.0);
      s << fmt(x, 5) << "," << fmt(y, 5) << " ";
    }
    s << "\"/>";
  }
  s << "</svg>";
  return s.str();
}

/// Histogram of one edge's errors in one series (before or after), over its own range.
std::string histogram(const std::vector<std::array<double, 3>>& errors, int edge, int series, const std::string& unit) {
  const int W = 235, H = 225, x0 = 40, bottom = H - 25, bins = 20;
  double lo = 0, hi = 0;
  for (const auto& v : errors) {
    lo = std::min(lo, v[edge]);
    hi = std::max(hi, v[edge]);
  }
  const double half = std::max({std::abs(lo), std::abs(hi), 1e-12});  // symmetric about zero
  std::vector<int> count(bins, 0);
  for (const auto& v : errors) ++count[std::size_t(std::clamp(int((v[edge] / half + 1) / 2 * bins), 0, bins - 1))];
  const int most = std::max(1, *std::max_element(count.begin(), count.end()));
  std::ostringstream s;
  s << "<svg class=\"hist\" data-series=\"" << (series == 0 ? "before" : "after") << "\" data-bins=\"" << bins
    << "\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  for (int b = 0; b < bins; ++b) {
    const double h = (bottom - 5) * double(count[std::size_t(b)]) / most;
    s << "<rect x=\"" << fmt(x0 + b * double(W - x0) / bins, 5) << "\" y=\"" << fmt(bottom - h, 5) << "\" width=\""
      << fmt(double(W - x0) / bins - 1, 4) << "\" height=\"" << fmt(h, 5) << "\" fill=\"" << colours[series]
      << "\" fill-opacity=\"0.7\"/>";
  }
  s << axes(W, H, x0,
            std::string(edge_names[edge]) + " error " + (series == 0 ? "before" : "after") + " (" + unit + ")", "poses",
            "-" + fmt(half, 3), "+" + fmt(half, 3), "0", std::to_string(most))
    << "</svg>";
  return s.str();
}

/// Singular values, log scale.
std::string spectrum_plot(const Identifiability& id) {
  const int W = 640, H = 225, x0 = 70, base = H - 25, n = std::max(1, int(id.singular_values.size()));
  std::ostringstream s;
  s << "<svg class=\"spectrum\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  const double top = std::log10(std::max(1e-300, id.singular_values.empty() ? 1.0 : id.singular_values[0]));
  const double bottom = top - 17;
  s << axes(W, H, x0, "singular value index", "log10 s (column-scaled, 1)", "1", std::to_string(n), fmt(bottom, 3),
            fmt(top, 3));
  for (int k = 0; k < int(id.singular_values.size()); ++k) {
    const double v = std::log10(std::max(1e-300, id.singular_values[std::size_t(k)]));
    const double h = (base - 5) * std::clamp((v - bottom) / (top - bottom), 0.0, 1.0);
    s << "<rect x=\"" << fmt(x0 + k * double(W - x0) / n, 5) << "\" y=\"" << fmt(base - h, 5) << "\" width=\""
      << fmt(double(W - x0) / n - 1, 4) << "\" height=\"" << fmt(h, 5) << "\" fill=\""
      << (k < id.rank ? "#2471a3" : "#c0392b") << "\"><title>s" << k + 1 << " = "
      << fmt(id.singular_values[std::size_t(k)], 4) << "</title></rect>";
  }
  s << "</svg>";
  return s.str();
}

}  // namespace

std::string three_digits(double x) { return fmt(x, 3); }

std::string Verdict::text() const {
  std::ostringstream t;
  const auto score = [&](const Score& s) {
    return three_digits(s.ratio()) + " x the noise floor (RMS " + three_digits(s.rms) + " against " +
           three_digits(s.floor) + " " + unit + ")";
  };
  t << "calibrated " << model << " at level " << level << ": " << poses << " poses, " << free
    << " free parameters, unit " << unit << "\n";
  t << "  residual   " << score(fit) << "; noise " << three_digits(noise_counts) << " counts per sample, "
    << samples_per_pose << " samples per pose\n";
  for (const Score& h : held_out) t << "  held out   " << h.source << ", " << h.poses << " poses: " << score(h) << "\n";
  t << "  condition  " << three_digits(condition_number) << " (bar " << three_digits(condition_number_bar) << ")\n";
  t << "  parameters " << free - gauge_count - undetermined_count << " determined, " << gauge_count
    << " gauge (fixed by convention: the data type cannot see them, kept at the start), " << undetermined_count
    << " not determined by these poses\n";
  t << "  for hcd    noise_counts " << three_digits(noise_counts) << ", edge_sigma " << three_digits(edge_sigma_m)
    << " m\n";
  t << "  verdict    " << (warnings.empty() ? "usable" : "over-fitted") << "\n";
  for (const std::string& n : next) t << "  next       " << n << "\n";
  return t.str();
}

std::string calibration_report_html(const Model<double>& start, const Result& r, const Verdict& v,
                                    const std::string& log) {
  double limit = 1e-9;
  for (const auto& e : r.errors_before)
    for (double x : e) limit = std::max(limit, std::abs(x));
  const Identifiability& id = r.identifiability;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>parakin calibration: "
    << escape(start.name) << "</title><style>body{font-family:sans-serif;margin:2em;max-width:1000px}"
    << "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
    << ".undetermined{background:#fde2e2}.gauge{background:#eef}.key "
       "span{display:inline-block;width:1em;height:0.6em;margin:0 4px}"
    << ".verdict{border:2px solid " << (v.warnings.empty() ? "#2471a3" : "#c0392b") << ";padding:0.5em 1em}"
    << ".warning{color:#c0392b;font-weight:bold}</style>"
    << "</head><body>\n<h1>Calibration of " << escape(start.name) << " at level " << escape(v.level) << "</h1>\n";
  h << "<div class=\"verdict\" id=\"verdict\"><h2>Verdict: " << (v.warnings.empty() ? "usable" : "over-fitted")
    << "</h2>\n";
  for (const std::string& w : v.warnings) h << "<p class=\"warning\">Over-fitting: " << escape(w) << "</p>\n";
  h << "<ul><li>Level <b>" << escape(v.level) << "</b>, unit <b>" << escape(v.unit) << "</b>, " << v.poses << " poses, "
    << v.free << " free parameters.</li>\n<li>Residual " << fmt(v.fit.ratio(), 3) << " &times; the noise floor (RMS "
    << fmt(v.fit.rms, 4) << " against " << fmt(v.fit.floor, 4) << " " << escape(v.unit) << ").</li>\n";
  for (const Score& s : v.held_out)
    h << "<li>Held out (" << escape(s.source) << ", " << s.poses << " poses): " << fmt(s.ratio(), 3)
      << " &times; the noise floor (RMS " << fmt(s.rms, 4) << " " << escape(v.unit) << ").</li>\n";
  h << "<li>Condition number " << fmt(v.condition_number, 4) << " (bar " << fmt(condition_number_bar, 4) << ").</li>\n"
    << "<li>Parameters: " << v.free - v.gauge_count - v.undetermined_count << " determined, " << v.gauge_count
    << " gauge (fixed by convention), " << v.undetermined_count << " not determined by these poses.</li>\n"
    << "<li>For hcd: <code>noise_counts " << fmt(v.noise_counts, 4) << "</code>, <code>edge_sigma "
    << fmt(v.edge_sigma_m, 4) << "</code> (m).</li></ul>\n<h3>Next step</h3><ol>\n";
  for (const std::string& n : v.next) h << "<li>" << escape(n) << "</li>\n";
  h << "</ol></div>\n";
  h << "<p>Log <code>" << escape(log) << "</code>, " << r.errors_before.size() << " poses, " << r.free_count
    << " free parameters, rank " << id.rank << ". " << (r.converged ? "Converged" : "<b>Did not converge</b>") << " ("
    << escape(r.message) << "), " << r.iterations << " iterations, " << r.starts << " starts. Cost "
    << fmt(r.initial_cost) << " &rarr; " << fmt(r.final_cost) << " (" << escape(v.unit) << "&sup2;).</p>\n";
  h << "<p class=\"key\"><span style=\"background:" << colours[0]
    << "\"></span>before <span style=\"background:" << colours[1] << "\"></span>after</p>\n";
  h << "<h2>Branch-end distance errors (" << escape(v.unit)
    << ")</h2>\n<table><tr><th>edge</th><th></th><th>min</th>"
       "<th>max</th><th>mean</th><th>std</th></tr>\n";
  for (int k = 0; k < 3; ++k)
    for (int b = 0; b < 2; ++b) {
      const EdgeStats& s = b == 0 ? r.before[k] : r.after[k];
      h << "<tr><td>" << edge_names[k] << "</td><td>" << (b == 0 ? "before" : "after") << "</td><td>" << fmt(s.min, 4)
        << "</td><td>" << fmt(s.max, 4) << "</td><td>" << fmt(s.mean, 4) << "</td><td>" << fmt(s.std, 4)
        << "</td></tr>\n";
    }
  h << "</table>\n";
  for (int k = 0; k < 3; ++k)
    h << "<h3>" << edge_names[k] << " per pose and histograms</h3>\n<div>" << pose_plot(r, k, limit, v.unit)
      << histogram(r.errors_before, k, 0, v.unit) << histogram(r.errors_after, k, 1, v.unit) << "</div>\n";
  h << "<h2>Identifiability</h2>\n<p>Condition number " << fmt(id.condition_number, 4) << ", O1 " << fmt(id.O1, 4)
    << ", O2 " << fmt(id.O2, 4) << ", O3 " << fmt(id.O3, 4) << ", O4 (noise amplification) " << fmt(id.O4, 4)
    << ". Singular values of the column-scaled Jacobian (red: null):</p>\n"
    << spectrum_plot(id) << "\n";
  if (!id.not_identifiable.empty()) {
    h << "<p>Directions the data do not determine (kept at the start along them):</p><ul>\n";
    for (const std::string& s : id.not_identifiable) h << "<li><code>" << escape(s) << "</code></li>\n";
    h << "</ul>\n";
  }
  h << "<h2>Parameters</h2>\n<p>Gauge: fixed by convention; no pose set of this kind can determine it (e.g. a rigid "
       "motion of the whole base on distances alone), so it is kept at its start value and the model is still "
       "usable. Not determined: these poses leave it free; more poses, moving every joint, would fix it.</p>\n"
       "<table><tr><th>name</th><th>start</th><th>calibrated</th><th>std error</th><th>determined</th></tr>\n";
  for (int i = 0; i < parameter_count; ++i) {
    if (!r.free[i]) continue;
    const char* cls = v.gauge[i] ? " class=\"gauge\"" : v.undetermined[i] ? " class=\"undetermined\"" : "";
    h << "<tr" << cls << "><td>" << escape(parameter_name(start, i)) << "</td><td>" << fmt(parameter(start, i), 7)
      << "</td><td>" << fmt(r.values[i], 7) << "</td><td>" << fmt(r.std_errors[i], 3) << "</td><td>"
      << (v.gauge[i]          ? "gauge"
          : v.undetermined[i] ? "no: not by these poses"
                              : "yes")
      << "</td></tr>\n";
  }
  h << "</table>\n</body></html>\n";
  return h.str();
}

}  // namespace parakin::cli
