/// @file plot.h
/// @brief Plots as PNG and SVG through gnuplot (a real plotting tool, run as a child process).
///
/// A Plot collects series (x/y data, style) and axis settings, writes the data and a gnuplot
/// script beside the image, and renders `<stem>.png` and `<stem>.svg`. Rendering is atomic (temporary
/// names, then rename); a missing gnuplot is an Io error naming the program.
#pragma once
#include <string>
#include <vector>

namespace grainlab {

struct PlotSeries {
  std::string title;
  std::vector<double> x;
  std::vector<double> y;
  std::string style = "lines";  ///< gnuplot style: lines, points, linespoints, boxes, steps
  int axis = 1;                 ///< 1 = left y axis, 2 = right y axis
  std::string color;            ///< "" = automatic, else e.g. "#1f77b4"
  double width = 2.0;
  /// Optional third column (same length as x): drawn as points coloured by z through the palette
  /// (residual maps); the colour box is labelled by Plot::cbLabel.
  std::vector<double> z;
};

class Plot {
 public:
  Plot(std::string title, std::string xlabel, std::string ylabel);
  Plot& add(PlotSeries s);
  Plot& y2label(std::string l) { mY2Label = std::move(l); return *this; }
  Plot& logX(bool v = true) { mLogX = v; return *this; }
  Plot& logY(bool v = true) { mLogY = v; return *this; }
  Plot& size(int w, int h) { mWidth = w; mHeight = h; return *this; }
  Plot& keyPosition(std::string k) { mKey = std::move(k); return *this; }
  /// Label of the colour box of series with z values.
  Plot& cbLabel(std::string l) { mCbLabel = std::move(l); return *this; }
  /// Symmetric colour range [-a, a] with a blue-white-red palette (signed residuals); 0 = automatic.
  Plot& symmetricPalette(double a) { mSymmetric = a; return *this; }
  /// Renders `<stem>.png` and `<stem>.svg` (stem = path without extension); returns the PNG path.
  /// Keeps `<stem>.gp` and `<stem>.dat` so users can restyle the figure.
  std::string render(const std::string& stem) const;
  /// The gnuplot script for a given data file and terminal (exposed for tests).
  std::string script(const std::string& dataFile, const std::string& terminal, const std::string& output) const;

 private:
  std::string mTitle, mXLabel, mYLabel, mY2Label, mKey = "top left", mCbLabel;
  double mSymmetric = 0;
  std::vector<PlotSeries> mSeries;
  bool mLogX = false, mLogY = false;
  int mWidth = 800, mHeight = 560;
};

/// Histogram helper: counts of `values` in `bins` equal bins over [lo, hi]; returns (centres, counts).
std::pair<std::vector<double>, std::vector<double>> histogram(const std::vector<double>& values, int bins, double lo,
                                                              double hi);

/// True if gnuplot is on PATH.
bool gnuplotAvailable();

}  // namespace grainlab
