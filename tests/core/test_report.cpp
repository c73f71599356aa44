#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "grainlab/core/error.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/plot.h"
#include "grainlab/core/report.h"

using namespace grainlab;
namespace fs = std::filesystem;

TEST(Report, EscapesAndRefusesMissingImages) {
  HtmlReport r("a <b>");
  r.paragraph("x < y & z").figure("missing.png", "none");
  std::string h = r.html();
  EXPECT_NE(h.find("a &lt;b&gt;"), std::string::npos);
  EXPECT_NE(h.find("x &lt; y &amp; z"), std::string::npos);
  auto dir = fs::temp_directory_path() / ("grainlab_rep_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  EXPECT_THROW(r.write((dir / "r.html").string()), Error);
  EXPECT_FALSE(fs::exists(dir / "r.html"));
}

TEST(Report, BuildsRunReportFromSummary) {
  auto dir = fs::temp_directory_path() / ("grainlab_run_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  EXPECT_THROW(buildRunReport(dir.string()), Error);  // no summary.json
  Json s;
  s["title"] = "Test run";
  s["summary"] = "One paragraph.";
  s["key_numbers"] = {{"grains", 30}, {"peak_stress_Pa", 1.5e6}};
  s["outputs"] = Json::array({{{"file", "summary.json"}, {"what", "numbers"}}});
  writeJsonAtomic((dir / "summary.json").string(), s);
  if (gnuplotAvailable()) {
    Plot p("c", "x", "y");
    p.add({"s", {0, 1}, {0, 1}});
    p.render((dir / "c").string());
    s["figures"] = Json::array({{{"file", "c.png"}, {"caption", "a curve"}}});
    writeJsonAtomic((dir / "summary.json").string(), s);
  }
  std::string out = buildRunReport(dir.string());
  std::string html = readTextFile(out);
  EXPECT_NE(html.find("Test run"), std::string::npos);
  EXPECT_NE(html.find("peak_stress_Pa"), std::string::npos);
  EXPECT_NE(html.find("1.5e+06"), std::string::npos);
  if (gnuplotAvailable()) {
    EXPECT_NE(html.find("src=\"c.png\""), std::string::npos);
  }
}
