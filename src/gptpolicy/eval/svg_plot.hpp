// Inline SVG charts for report.html: grouped bars and strip plots, drawn as plain markup (no
// script, no external resource) so the page is self-contained. Every label is escaped here.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace gptpolicy::eval {

//! Text for HTML (and inline SVG) content and attribute values: & < > " ' escaped, control
//! characters other than tab and newline replaced by U+FFFD.
std::string escape_html(std::string_view text);

struct SvgBar {
  std::string series;  //!< which series (a policy): one colour per series
  double value = 0.0;  //!< in [0, max_value]; clamped
  std::string text;    //!< printed above the bar, e.g. "2/3"
};
struct SvgBarGroup {
  std::string label;  //!< under the group, e.g. a condition
  std::vector<SvgBar> bars;
};

//! Grouped vertical bars on a 0..max_value axis; `series` lists the legend in colour order.
//! Each bar is a <rect class="bar" data-series=... data-value=...>.
std::string svg_bar_chart(const std::string& title, const std::vector<SvgBarGroup>& groups,
                          const std::vector<std::string>& series, double max_value,
                          const std::string& value_label);

struct SvgStrip {
  std::string label;           //!< the row, e.g. "task / condition / policy"
  std::vector<double> values;  //!< one dot each; non-finite values are left out
};

//! One horizontal row of dots per strip on a shared 0..max axis, with a tick at each row's mean.
//! Each dot is a <circle class="dot" data-value=...>.
std::string svg_strip_chart(const std::string& title, const std::vector<SvgStrip>& strips,
                            const std::string& value_label);

}  // namespace gptpolicy::eval
