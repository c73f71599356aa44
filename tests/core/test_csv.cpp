#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include <filesystem>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"

using namespace grainlab;
namespace fs = std::filesystem;

namespace {
ErrorKind kindOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.kind();
  }
  return ErrorKind::Internal;
}
std::string tmpDir() {
  auto d = fs::temp_directory_path() / ("grainlab_csv_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d.string();
}
}  // namespace

TEST(Csv, RoundTripFullPrecision) {
  Table t({"id", "x", "radius"});
  t.addRow({0, 1.0 / 3.0, 3.5e-4});
  t.addRow({1, -2.5e-7, 4.2e-4});
  std::string path = tmpDir() + "/t.csv";
  writeCsv(path, t);
  Table r = readCsv(path);
  ASSERT_EQ(r.rows(), 2u);
  ASSERT_EQ(r.columns(), t.columns());
  EXPECT_NEAR(r.at(0, "x"), 1.0 / 3.0, 1e-10);
  EXPECT_DOUBLE_EQ(r.at(1, "radius"), 4.2e-4);
}

TEST(Csv, RejectsMalformed) {
  EXPECT_EQ(kindOf([] { parseCsv("", "e.csv"); }), ErrorKind::Format);
  EXPECT_EQ(kindOf([] { parseCsv("a,b\n1,2,3\n", "r.csv"); }), ErrorKind::Format);
  EXPECT_EQ(kindOf([] { parseCsv("a,b\n1,x\n", "n.csv"); }), ErrorKind::Format);
  EXPECT_EQ(kindOf([] { parseCsv("a,b\n1,nan\n", "nan.csv"); }), ErrorKind::Value);
  EXPECT_EQ(kindOf([] { parseCsv("a,a\n1,2\n", "d.csv"); }), ErrorKind::Format);
  EXPECT_EQ(kindOf([] { readCsv("/nonexistent/file.csv"); }), ErrorKind::Io);
  Table ok = parseCsv("a, b\r\n1, 2\r\n\n3,4\n", "ok.csv");
  EXPECT_EQ(ok.rows(), 2u);
  EXPECT_EQ(kindOf([&] { ok.requireColumns({"a", "c"}, "ok.csv"); }), ErrorKind::Format);
  CsvReadOptions o;
  o.allowNonFinite = true;
  EXPECT_EQ(parseCsv("a\nnan\n", "x", o).rows(), 1u);
}

TEST(Json, ErrorsNameKeys) {
  std::string path = tmpDir() + "/bad.json";
  writeTextFileAtomic(path, "{\"a\": 1, ");
  EXPECT_EQ(kindOf([&] { readJsonFile(path); }), ErrorKind::Format);
  Json j = Json::parse(R"({"specimen": {"radius": "big"}})");
  try {
    jsonNumber(j["specimen"], "radius", "e.json", "specimen");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "specimen.radius");
  }
  EXPECT_DOUBLE_EQ(jsonNumberOr(j, "missing", 2.0, "e.json"), 2.0);
}

TEST(AtomicFile, NoPartialOutputOnFailure) {
  std::string dir = tmpDir();
  std::string final = dir + "/out.txt";
  fs::remove(final);
  {
    AtomicOutput out(final);
    std::FILE* f = std::fopen(out.tempPath().c_str(), "w");
    std::fputs("partial", f);
    std::fclose(f);
    // no commit: destructor removes the temporary
  }
  EXPECT_FALSE(fs::exists(final));
  for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".out.txt.tmp"), std::string::npos);
  writeTextFileAtomic(final, "done");
  EXPECT_EQ(readTextFile(final), "done");
  EXPECT_EQ(kindOf([&] { writeTextFileAtomic(dir + "/no/such/dir/x.txt", "a"); }), ErrorKind::Io);
}
