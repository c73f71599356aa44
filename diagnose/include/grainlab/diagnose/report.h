/// @file report.h
/// @brief OUT_DIR/diagnosis.json, OUT_DIR/report.html and its PNG plots (gnuplot, pngcairo).
#pragma once
#include <string>

#include "grainlab/diagnose/diagnosis.h"

namespace grainlab::diagnose {

struct ReportOptions {
  std::string gnuplot = "gnuplot";  ///< executable; plots are skipped (and said so) if it fails
  bool plots = true;
};

/// Writes diagnosis.json (atomically), the plot data and PNGs, and report.html into outDir.
/// Returns the number of plots drawn.
int writeDiagnosisOutputs(const Diagnosis& d, const std::string& outDir, const ReportOptions& opt = {});

}  // namespace grainlab::diagnose
