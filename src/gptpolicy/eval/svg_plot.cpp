#include "gptpolicy/eval/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace gptpolicy::eval {
namespace {

// Colour-blind-safe (Okabe-Ito) series colours, repeated past eight series.
const char* const kColours[] = {"#0072B2", "#E69F00", "#009E73", "#CC79A7",
                                "#56B4E9", "#D55E00", "#F0E442", "#000000"};

const char* colour(size_t i) { return kColours[i % (sizeof(kColours) / sizeof(kColours[0]))]; }

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", std::isfinite(v) ? v : 0.0);
  return buf;
}

// A short axis figure: integers plainly, else two significant decimals.
std::string tick(double v) {
  char buf[32];
  if (std::fabs(v - std::round(v)) < 1e-9)
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  else
    std::snprintf(buf, sizeof(buf), "%.2g", v);
  return buf;
}

// A data attribute's figure: six significant digits.
std::string datum(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

// A "nice" upper bound (1, 2 or 5 times a power of ten) at or above v.
double nice_max(double v) {
  if (!(v > 0.0) || !std::isfinite(v)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= v) return m * p;
  return 10.0 * p;
}

std::string open_svg(double width, double height, const std::string& kind,
                     const std::string& title) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" data-plot=\"" +
         escape_html(kind) + "\" width=\"" + num(width) + "\" height=\"" + num(height) +
         "\" viewBox=\"0 0 " + num(width) + " " + num(height) + "\" role=\"img\"><title>" +
         escape_html(title) + "</title>";
}

std::string text(double x, double y, const std::string& s, const char* anchor = "middle",
                 const char* extra = "") {
  return "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" text-anchor=\"" + anchor + "\"" + extra +
         ">" + escape_html(s) + "</text>";
}

}  // namespace

std::string escape_html(std::string_view in) {
  std::string out;
  out.reserve(in.size());
  for (char c : in) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n')
          out += "&#xFFFD;";
        else
          out += c;
    }
  }
  return out;
}

std::string svg_bar_chart(const std::string& title, const std::vector<SvgBarGroup>& groups,
                          const std::vector<std::string>& series, double max_value,
                          const std::string& value_label) {
  const double bar_w = 22, gap = 26, left = 48, top = 28, plot_h = 150, bottom = 44;
  size_t bars = 0;
  for (const auto& g : groups) bars += std::max<size_t>(g.bars.size(), 1);
  const double plot_w = std::max(120.0, bars * bar_w + groups.size() * gap + gap);
  const double legend_h = series.size() > 1 ? 18.0 * series.size() : 0.0;
  const double width = left + plot_w + 16, height = top + plot_h + bottom + legend_h;
  if (!(max_value > 0.0) || !std::isfinite(max_value)) max_value = 1.0;

  std::string s = open_svg(width, height, "bars", title);
  s += text(left, 16, title, "start", " font-weight=\"bold\" font-size=\"13\"");
  // The value axis with five ticks.
  for (int i = 0; i <= 4; ++i) {
    const double v = max_value * i / 4, y = top + plot_h - plot_h * i / 4;
    s += "<line x1=\"" + num(left) + "\" x2=\"" + num(left + plot_w) + "\" y1=\"" + num(y) +
         "\" y2=\"" + num(y) + "\" stroke=\"#ddd\"/>";
    s += text(left - 6, y + 4, tick(v), "end", " font-size=\"10\"");
  }
  s += text(
      12, top + plot_h / 2, value_label, "middle",
      (" font-size=\"10\" transform=\"rotate(-90 12 " + num(top + plot_h / 2) + ")\"").c_str());
  double x = left + gap;
  for (const auto& g : groups) {
    const double group_x = x;
    for (const auto& b : g.bars) {
      const double v = std::clamp(std::isfinite(b.value) ? b.value : 0.0, 0.0, max_value);
      const double h = plot_h * v / max_value, y = top + plot_h - h;
      const auto it = std::find(series.begin(), series.end(), b.series);
      const size_t ci = static_cast<size_t>(it - series.begin());
      s += "<rect class=\"bar\" data-series=\"" + escape_html(b.series) + "\" data-value=\"" +
           escape_html(datum(v)) + "\" x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" +
           num(bar_w - 2) + "\" height=\"" + num(h) + "\" fill=\"" + colour(ci) + "\"><title>" +
           escape_html(b.series + ": " + b.text) + "</title></rect>";
      s += text(x + (bar_w - 2) / 2, y - 3, b.text, "middle", " font-size=\"9\"");
      x += bar_w;
    }
    if (g.bars.empty()) x += bar_w;
    s += text((group_x + x) / 2, top + plot_h + 14, g.label, "middle", " font-size=\"10\"");
    x += gap;
  }
  s += "<line x1=\"" + num(left) + "\" x2=\"" + num(left + plot_w) + "\" y1=\"" +
       num(top + plot_h) + "\" y2=\"" + num(top + plot_h) + "\" stroke=\"#333\"/>";
  if (series.size() > 1)
    for (size_t i = 0; i < series.size(); ++i) {
      const double y = top + plot_h + bottom + 18.0 * i;
      s += "<rect x=\"" + num(left) + "\" y=\"" + num(y - 9) +
           "\" width=\"10\" height=\"10\" fill=\"" + colour(i) + "\"/>";
      s += text(left + 16, y, series[i], "start", " font-size=\"10\"");
    }
  return s + "</svg>";
}

std::string svg_strip_chart(const std::string& title, const std::vector<SvgStrip>& strips,
                            const std::string& value_label) {
  const double left = 260, top = 28, row_h = 20, plot_w = 380, bottom = 34;
  double hi = 0.0;
  for (const auto& st : strips)
    for (double v : st.values)
      if (std::isfinite(v)) hi = std::max(hi, v);
  const double max_value = nice_max(hi);
  const double plot_h = row_h * std::max<size_t>(strips.size(), 1);
  const double width = left + plot_w + 24, height = top + plot_h + bottom;
  const auto px = [&](double v) {
    return left + plot_w * std::clamp(v, 0.0, max_value) / max_value;
  };

  std::string s = open_svg(width, height, "strip", title);
  s += text(8, 16, title, "start", " font-weight=\"bold\" font-size=\"13\"");
  for (int i = 0; i <= 4; ++i) {
    const double v = max_value * i / 4, xx = px(v);
    s += "<line x1=\"" + num(xx) + "\" x2=\"" + num(xx) + "\" y1=\"" + num(top) + "\" y2=\"" +
         num(top + plot_h) + "\" stroke=\"#ddd\"/>";
    s += text(xx, top + plot_h + 14, tick(v), "middle", " font-size=\"10\"");
  }
  s += text(left + plot_w / 2, top + plot_h + 28, value_label, "middle", " font-size=\"10\"");
  for (size_t r = 0; r < strips.size(); ++r) {
    const double y = top + row_h * r + row_h / 2;
    s += text(left - 8, y + 4, strips[r].label, "end", " font-size=\"10\"");
    std::vector<double> finite;
    for (double v : strips[r].values)
      if (std::isfinite(v)) finite.push_back(v);
    for (size_t k = 0; k < finite.size(); ++k) {
      // A small deterministic vertical jitter keeps equal values visible as separate dots.
      const double jitter = (static_cast<double>(k % 5) - 2.0) * 2.0;
      s += "<circle class=\"dot\" data-value=\"" + escape_html(datum(finite[k])) + "\" cx=\"" +
           num(px(finite[k])) + "\" cy=\"" + num(y + jitter) +
           "\" r=\"3.5\" fill=\"#0072B2\" fill-opacity=\"0.7\"/>";
    }
    if (!finite.empty()) {
      const double mean =
          std::accumulate(finite.begin(), finite.end(), 0.0) / static_cast<double>(finite.size());
      s += "<line class=\"mean\" x1=\"" + num(px(mean)) + "\" x2=\"" + num(px(mean)) + "\" y1=\"" +
           num(y - 8) + "\" y2=\"" + num(y + 8) + "\" stroke=\"#D55E00\" stroke-width=\"2\"/>";
    }
  }
  return s + "</svg>";
}

}  // namespace gptpolicy::eval
