// Private to the report writer: small inline-SVG plots for report.html, with no library and nothing
// fetched at view time. Each plot is one <svg class="plot"> with a viewBox (it scales to its container's
// width), axes with ticks and labels, a legend when it has more than one series, and data-points = the
// number of data values drawn (0 for an empty plot, which says so in its middle). Colours are CSS colours
// ("#rrggbb"); text is escaped here.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace hewmesh::pipeline::svg {

// "Nice" tick values (1, 2 or 5 × 10^k apart) covering [lo, hi] with about `count` intervals; lo < hi
// after widening a degenerate range. values run from the first multiple of step ≥ lo to the last ≤ hi.
struct Ticks {
  double step = 1;
  std::vector<double> values;
};
Ticks nice_ticks(double lo, double hi, int count = 5);

// A tick's text with as many decimals as step needs; values of 10 000 and more as "12k" or "1.2M".
std::string tick_label(double v, double step, double largest);

struct Axis {
  std::string label;             // what and in which unit: "iteration", "seconds"
  std::optional<double> lo, hi;  // fixed ends; otherwise the data's range rounded out to ticks
  bool include_zero = false;     // the data's range is widened to include 0
};

// A vertical reference line (a bound) at x, with a short label at its top.
struct Marker {
  double x = 0;
  std::string label;
};

struct Line {
  std::string name, colour;
  std::vector<double> x, y;  // the same length
  bool dashed = false;
};

struct LinePlot {
  std::string aria_label;  // the plot's title, for screen readers and the DOM test
  Axis x, y;
  std::vector<Line> lines;
};
std::string line_plot(const LinePlot& p);

// Counts over the same bins, all drawn on one axis as step outlines (the last series filled lightly),
// so that a "before" and an "after" compare bin by bin.
struct HistogramSeries {
  std::string name, colour;
  std::vector<double> counts;  // one per bin
};

struct HistogramPlot {
  std::string aria_label;
  Axis x, y;
  std::vector<double> edges;  // bins + 1 ascending bin edges
  std::vector<HistogramSeries> series;
  std::vector<Marker> bounds;
};
std::string histogram_plot(const HistogramPlot& p);

// Horizontal bars: one row per label, each with spans from `from` to `to` on the value axis (a time
// chart: start and end; a deviation chart: 0 and the value). A row's spans share its height, one lane
// each. A hatched span is drawn lighter with diagonal stripes (a stage that ran beside others).
struct BarSpan {
  double from = 0, to = 0;
  std::string colour;
  std::string text;  // drawn after the bar's end ("22.96 s", "−0.60%")
  bool hatched = false;
  std::string tooltip;
};

struct BarRow {
  std::string label;
  std::vector<BarSpan> spans;
};

struct LegendEntry {
  std::string name, colour;
  bool hatched = false;
};

struct BarChart {
  std::string aria_label;
  Axis x;
  std::vector<BarRow> rows;
  std::vector<Marker> markers;
  std::vector<LegendEntry> legend;
  int width = 520;  // viewBox width: narrower charts get relatively larger text
};
std::string bar_chart(const BarChart& c);

}  // namespace hewmesh::pipeline::svg
