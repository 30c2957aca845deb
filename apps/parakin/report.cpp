// SPDX-License-Identifier: BSD-3-Clause
// The calibration report (report.hpp).

#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace parakin::cli {
namespace {

using namespace parakin::calibration;

const char* const edge_names[3] = {"AB", "BC", "AC"};
const char* const colours[2] = {"#c0392b", "#2471a3"};  // before, after

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string fmt(double x, int precision = 6) {
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}

/// Distance error per pose of one edge, before and after, as an SVG line plot.
std::string pose_plot(const Result& r, int edge, double limit) {
  const int W = 640, H = 200, n = int(r.errors_before.size());
  std::ostringstream s;
  s << "<svg class=\"plot\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  s << "<line x1=\"40\" y1=\"" << H / 2 << "\" x2=\"" << W << "\" y2=\"" << H / 2 << "\" stroke=\"#999\"/>";
  s << "<text x=\"2\" y=\"12\" font-size=\"10\">+" << fmt(limit, 3) << "</text><text x=\"2\" y=\"" << H - 2
    << "\" font-size=\"10\">-" << fmt(limit, 3) << "</text>";
  for (int series = 0; series < 2; ++series) {
    const auto& e = series == 0 ? r.errors_before : r.errors_after;
    s << "<polyline fill=\"none\" stroke=\"" << colours[series] << "\" stroke-width=\"1.2\" points=\"";
    for (int k = 0; k < n; ++k) {
      const double x = 40 + (W - 45) * (n > 1 ? double(k) / (n - 1) : 0.5);
      const double y = H / 2.0 - (H / 2.0 - 4) * std::clamp(e[std::size_t(k)][edge] / limit, -1.0, 1.0);
      s << fmt(x, 5) << "," << fmt(y, 5) << " ";
    }
    s << "\"/>";
  }
  s << "</svg>";
  return s.str();
}

/// Histograms of one edge's errors, before and after.
std::string histogram(const Result& r, int edge, double limit) {
  const int W = 320, H = 200, bins = 30;
  std::ostringstream s;
  s << "<svg class=\"hist\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  for (int series = 0; series < 2; ++series) {
    const auto& e = series == 0 ? r.errors_before : r.errors_after;
    std::vector<int> count(bins, 0);
    for (const auto& v : e) {
      const int b = std::clamp(int((v[edge] / limit + 1) / 2 * bins), 0, bins - 1);
      ++count[std::size_t(b)];
    }
    const int most = std::max(1, *std::max_element(count.begin(), count.end()));
    for (int b = 0; b < bins; ++b) {
      const double h = (H - 20) * double(count[std::size_t(b)]) / most;
      s << "<rect x=\"" << fmt(b * double(W) / bins, 5) << "\" y=\"" << fmt(H - 15 - h, 5) << "\" width=\""
        << fmt(double(W) / bins - 1, 4) << "\" height=\"" << fmt(h, 5) << "\" fill=\"" << colours[series]
        << "\" fill-opacity=\"0.5\"/>";
    }
  }
  s << "<text x=\"0\" y=\"" << H - 2 << "\" font-size=\"10\">-" << fmt(limit, 3) << "</text><text x=\"" << W - 40
    << "\" y=\"" << H - 2 << "\" font-size=\"10\">+" << fmt(limit, 3) << "</text></svg>";
  return s.str();
}

/// Singular values, log scale.
std::string spectrum_plot(const Identifiability& id) {
  const int W = 640, H = 200, n = int(id.singular_values.size());
  std::ostringstream s;
  s << "<svg class=\"spectrum\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  const double top = std::log10(std::max(1e-300, id.singular_values.empty() ? 1.0 : id.singular_values[0]));
  const double bottom = top - 17;
  for (int k = 0; k < n; ++k) {
    const double v = std::log10(std::max(1e-300, id.singular_values[std::size_t(k)]));
    const double h = (H - 10) * std::clamp((v - bottom) / (top - bottom), 0.0, 1.0);
    s << "<rect x=\"" << fmt(k * double(W) / n, 5) << "\" y=\"" << fmt(H - h, 5) << "\" width=\""
      << fmt(double(W) / n - 1, 4) << "\" height=\"" << fmt(h, 5) << "\" fill=\"" << (k < id.rank ? "#2471a3" : "#c0392b")
      << "\"><title>s" << k + 1 << " = " << fmt(id.singular_values[std::size_t(k)], 4) << "</title></rect>";
  }
  s << "</svg>";
  return s.str();
}

}  // namespace

std::string calibration_report_html(const Model<double>& start, const Result& r, const std::string& log) {
  double limit = 1e-9;
  for (const auto& e : r.errors_before)
    for (double v : e) limit = std::max(limit, std::abs(v));
  const Identifiability& id = r.identifiability;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>parakin calibration: "
    << escape(start.name) << "</title><style>body{font-family:sans-serif;margin:2em;max-width:1000px}"
    << "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
    << ".undetermined{background:#fde2e2}.key span{display:inline-block;width:1em;height:0.6em;margin:0 4px}</style>"
    << "</head><body>\n<h1>Calibration of " << escape(start.name) << "</h1>\n";
  h << "<p>Log <code>" << escape(log) << "</code>, " << r.errors_before.size() << " poses, " << r.free_count
    << " free parameters, rank " << id.rank << ". " << (r.converged ? "Converged" : "<b>Did not converge</b>") << " ("
    << escape(r.message) << "), " << r.iterations << " iterations, " << r.starts << " starts. Cost "
    << fmt(r.initial_cost) << " &rarr; " << fmt(r.final_cost) << ".</p>\n";
  h << "<p class=\"key\"><span style=\"background:" << colours[0] << "\"></span>before <span style=\"background:"
    << colours[1] << "\"></span>after</p>\n";
  h << "<h2>Branch-end distance errors</h2>\n<table><tr><th>edge</th><th></th><th>min</th><th>max</th><th>mean</th>"
       "<th>std</th></tr>\n";
  for (int k = 0; k < 3; ++k)
    for (int b = 0; b < 2; ++b) {
      const EdgeStats& s = b == 0 ? r.before[k] : r.after[k];
      h << "<tr><td>" << edge_names[k] << "</td><td>" << (b == 0 ? "before" : "after") << "</td><td>" << fmt(s.min, 4)
        << "</td><td>" << fmt(s.max, 4) << "</td><td>" << fmt(s.mean, 4) << "</td><td>" << fmt(s.std, 4) << "</td></tr>\n";
    }
  h << "</table>\n";
  for (int k = 0; k < 3; ++k)
    h << "<h3>" << edge_names[k] << " per pose and histogram</h3>\n<div>" << pose_plot(r, k, limit) << histogram(r, k, limit)
      << "</div>\n";
  h << "<h2>Identifiability</h2>\n<p>Condition number " << fmt(id.condition_number, 4) << ", O1 " << fmt(id.O1, 4)
    << ", O2 " << fmt(id.O2, 4) << ", O3 " << fmt(id.O3, 4) << ", O4 (noise amplification) " << fmt(id.O4, 4)
    << ". Singular values of the column-scaled Jacobian (red: null):</p>\n" << spectrum_plot(id) << "\n";
  if (!id.not_identifiable.empty()) {
    h << "<p>Not determined by the data (kept at the start along these directions):</p><ul>\n";
    for (const std::string& s : id.not_identifiable) h << "<li><code>" << escape(s) << "</code></li>\n";
    h << "</ul>\n";
  }
  h << "<h2>Parameters</h2>\n<table><tr><th>name</th><th>start</th><th>calibrated</th><th>std error</th>"
       "<th>identifiable</th></tr>\n";
  for (int i = 0; i < parameter_count; ++i) {
    if (!r.free[i]) continue;
    h << "<tr" << (id.undetermined[i] ? " class=\"undetermined\"" : "") << "><td>" << escape(parameter_name(start, i))
      << "</td><td>" << fmt(parameter(start, i), 7) << "</td><td>" << fmt(r.values[i], 7) << "</td><td>"
      << fmt(r.std_errors[i], 3) << "</td><td>" << (id.undetermined[i] ? "no (gauge)" : "yes") << "</td></tr>\n";
  }
  h << "</table>\n</body></html>\n";
  return h.str();
}

}  // namespace parakin::cli
