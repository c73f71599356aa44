#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "grainlab/core/plot.h"
#include "grainlab/core/progress.h"

using namespace grainlab;
namespace fs = std::filesystem;

TEST(Plot, ScriptNamesSeriesAndAxes) {
  Plot p("stress-strain", "axial strain", "stress (Pa)");
  p.add({"top", {0, 1}, {0, 2}}).add({"bottom", {0, 1}, {0, 1.5}, "points", 2});
  p.y2label("ratio");
  std::string s = p.script("d.dat", "pngcairo", "o.png");
  EXPECT_NE(s.find("index 0"), std::string::npos);
  EXPECT_NE(s.find("index 1"), std::string::npos);
  EXPECT_NE(s.find("axes x1y2"), std::string::npos);
  EXPECT_NE(s.find("\"top\""), std::string::npos);
  EXPECT_THROW(p.add({"bad", {0, 1}, {0}}), std::exception);
}

TEST(Plot, RendersNonEmptyPngAndSvg) {
  if (!gnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  auto dir = fs::temp_directory_path() / ("grainlab_plot_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) { x.push_back(i * 0.001); y.push_back(1e6 * i * i); }
  Plot p("test", "strain", "stress");
  p.add({"curve", x, y});
  std::string png = p.render((dir / "curve").string());
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 2000u);
  std::ifstream f(png, std::ios::binary);
  char sig[8];
  f.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_TRUE(fs::exists(dir / "curve.svg"));
  EXPECT_TRUE(fs::exists(dir / "curve.gp"));
  for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos);
}

TEST(Plot, Histogram) {
  auto [c, n] = histogram({0.1, 0.2, 0.9, 1.0, -5, NAN}, 2, 0.0, 1.0);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0], 0.25);
  EXPECT_DOUBLE_EQ(n[0], 2);
  EXPECT_DOUBLE_EQ(n[1], 2);
}

TEST(Progress, LineShowsPercentRateEta) {
  setVerbosity(Verbosity::Quiet);
  Progress p("DEM steps", 1000, "steps");
  EXPECT_FALSE(p.enabled());
  std::string l = p.line(500, 10.0);
  EXPECT_NE(l.find("50.0%"), std::string::npos);
  EXPECT_NE(l.find("50 steps/s"), std::string::npos);
  EXPECT_NE(l.find("ETA 0:10"), std::string::npos);
  setVerbosity(Verbosity::Normal);
}
