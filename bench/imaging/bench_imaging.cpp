// 512^3 imaging benchmark (issue 3): filter -> threshold -> watershed -> grain table, with time and
// peak memory per stage. Usage: bench_imaging_pipeline N [RAW_OUT]   (N = edge, default 512)
// Writes the grey phantom as little-endian float32 to RAW_OUT (for the scikit-image comparison).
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
  const int n = argc > 1 ? std::atoi(argv[1]) : 512;
  using clk = std::chrono::steady_clock;
  auto secs = [](clk::time_point a) { return std::chrono::duration<double>(clk::now() - a).count(); };
  SynthOptions so;
  so.nx = so.ny = so.nz = n;
  so.radiusMin = 10;
  so.radiusMax = 14;
  so.grainCount = static_cast<int>(0.45 * double(n) * n * n / (4.19 * 12 * 12 * 12));
  so.relaxIterations = 80;
  so.secondScan = false;
  so.snr = 5;
  auto t = clk::now();
  SynthResult s = synthesizePacking(so);
  std::printf("phantom: %dx%dx%d, %zu grains, synth %.1f s\n", n, n, n, s.scan0.grains.size(), secs(t));
  if (argc > 2) {
    std::ofstream f(argv[2], std::ios::binary);
    f.write(reinterpret_cast<const char*>(s.scan0.grey.data()), s.scan0.grey.size() * sizeof(float));
  }
  Volume<float> grey = std::move(s.scan0.grey);
  s = SynthResult();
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
  auto grains = measureGrains(L, {}, &grey);
  double tTable = secs(t);
  t = clk::now();
  auto contacts = findContacts(L, {}, &grey);
  double zmean = setCoordination(grains, contacts);
  double tContacts = secs(t);
  double total = secs(t0);
  double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("grainlab: filter %.2f s | threshold+holes+specks %.2f s | EDT+watershed %.2f s | grain table %.2f s | "
              "contacts %.2f s | total %.2f s wall, %.2f s CPU (all threads) | peak RSS %.2f GiB (phantom stage %.2f GiB) | %d grains, %zu contacts, Z %.2f\n",
              tFilter, tThr, tWs, tTable, tContacts, total, cpu, peakGiB(), base, rep.regions, contacts.size(), zmean);
  return 0;
}
