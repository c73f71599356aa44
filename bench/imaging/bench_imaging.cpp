// 512^3 imaging benchmark (issue 3): filter -> threshold -> watershed -> grain table -> contacts, with
// time and peak memory per stage. Usage: see main() (N [RAW] | generate N RAW | run N RAW).
#include <sys/resource.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "grainlab/imaging/contacts.h"
#include "grainlab/imaging/filters.h"
#include "grainlab/imaging/grain_table.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/imaging/synth.h"

using namespace grainlab;
using namespace grainlab::imaging;

static double peakGiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / (1024.0 * 1024.0);
}

int main(int argc, char** argv) {
  // Forms: bench_imaging_pipeline N [RAW]       build the phantom (writes RAW if given), then time
  //        bench_imaging_pipeline generate N RAW  only build the phantom and write RAW
  //        bench_imaging_pipeline run N RAW       time the pipeline on RAW (phantom not in the process)
  std::string mode = "both";
  int arg = 1;
  if (argc > 1 && (std::string(argv[1]) == "generate" || std::string(argv[1]) == "run")) mode = argv[arg++];
  const int n = argc > arg ? std::atoi(argv[arg]) : 512;
  const char* raw = argc > arg + 1 ? argv[arg + 1] : nullptr;
  if (n < 32 || n > 2048) { std::fprintf(stderr, "N must be in [32, 2048]\n"); return 2; }
  if (mode != "both" && !raw) { std::fprintf(stderr, "%s needs N and RAW\n", mode.c_str()); return 2; }
  using clk = std::chrono::steady_clock;
  auto secs = [](clk::time_point a) { return std::chrono::duration<double>(clk::now() - a).count(); };
  auto t = clk::now();
  Volume<float> grey;
  if (mode == "run") {
    grey = Volume<float>(n, n, n, 1e-5, Vec3::Zero(), 0.f);
    std::ifstream f(raw, std::ios::binary);
    f.read(reinterpret_cast<char*>(grey.data()), static_cast<std::streamsize>(grey.size() * sizeof(float)));
    if (!f || f.gcount() != static_cast<std::streamsize>(grey.size() * sizeof(float))) {
      std::fprintf(stderr, "%s: expected %zu bytes of float32 (%d^3)\n", raw, grey.size() * sizeof(float), n);
      return 2;
    }
    std::printf("phantom: %dx%dx%d read from %s in %.1f s\n", n, n, n, raw, secs(t));
  } else {
    SynthOptions so;
    so.nx = so.ny = so.nz = n;
    so.radiusMin = 10;
    so.radiusMax = 14;
    so.grainCount = static_cast<int>(0.45 * double(n) * n * n / (4.19 * 12 * 12 * 12));
    so.relaxIterations = 80;
    so.secondScan = false;
    so.snr = 5;
    SynthResult s = synthesizePacking(so);
    std::printf("phantom: %dx%dx%d, %zu grains, synth %.1f s\n", n, n, n, s.scan0.grains.size(), secs(t));
    if (raw) {
      std::ofstream f(raw, std::ios::binary);
      f.write(reinterpret_cast<const char*>(s.scan0.grey.data()), static_cast<std::streamsize>(s.scan0.grey.size() * sizeof(float)));
      if (!f) { std::fprintf(stderr, "cannot write %s\n", raw); return 2; }
    }
    if (mode == "generate") return 0;
    grey = std::move(s.scan0.grey);
  }
  const double base = peakGiB();
  const std::clock_t c0 = std::clock();
  auto t0 = clk::now();
  t = clk::now();
  Volume<float> f = gaussianFilter(grey, 1.0);
  double tFilter = secs(t);
  t = clk::now();
  Histogram h = histogram(f, 1024);
  double thr = intermeansThreshold(h, otsuThreshold(h));
  Mask m = threshold(f, thr);
  f = Volume<float>();
  m = fillHoles(m);
  m = removeSmallComponents(m, 30);
  double tThr = secs(t);
  t = clk::now();
  WatershedReport rep;
  LabelVolume L = watershedSeparate(m, {}, &rep);
  double tWs = secs(t);
  m = Mask();
  t = clk::now();
  // the pore / grain levels once for the table and the contacts (each would otherwise find them)
  const auto levels = phaseLevels(grey, L);
  GrainTableOptions gto;
  gto.poreLevel = levels.first;
  gto.grainLevel = levels.second;
  auto grains = measureGrains(L, gto, &grey);
  double tTable = secs(t);
  t = clk::now();
  ContactOptions co;
  co.poreLevel = levels.first;
  co.grainLevel = levels.second;
  auto contacts = findContacts(L, co, &grey);
  double zmean = setCoordination(grains, contacts);
  double tContacts = secs(t);
  double total = secs(t0);
  double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("grainlab: filter %.2f s | threshold+holes+specks %.2f s | EDT+watershed %.2f s | grain table %.2f s | "
              "contacts %.2f s | total %.2f s wall, %.2f s CPU (all threads) | peak RSS %.2f GiB (before the pipeline %.2f GiB) | %d grains, %zu contacts, Z %.2f\n",
              tFilter, tThr, tWs, tTable, tContacts, total, cpu, peakGiB(), base, rep.regions, contacts.size(), zmean);
  return 0;
}
