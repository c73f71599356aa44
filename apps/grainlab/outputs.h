/// @file outputs.h
/// @brief What people look at (issue 8): ParaView view scripts beside every kind of output, 3-D renders
/// of those scripts with ParaView's own Python, gnuplot figures of every kind of run folder, and the
/// HTML report of `grainlab report RUN_DIR` (docs/outputs.md).
#pragma once
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace grainlab::cli {

// ---- view scripts (pvpython), written beside the outputs ----------------------------------------
/// DIR/view.py for a `simulate` folder: sphere glyphs by radius coloured by fracture, force-chain tubes
/// scaled by force, broken bonds coloured by mode, faint walls (only the series that exist).
std::string writeSimulationView(const std::string& dir, const std::string& title);
/// `<stem>_view.py` beside a .vti volume: three orthogonal slices coloured by `array`.
std::string writeImageView(const std::string& vtiPath, const std::string& array, const std::string& title);
/// `<stem>_view.py` beside a .vtp of grain surfaces: meshes coloured by grain_id.
std::string writeSurfaceView(const std::string& vtpPath, const std::string& title);
/// `<stem>_view.py` beside a .vtu of spheres (radius point array), coloured by `colourBy` ("" = plain).
std::string writeSpheresView(const std::string& vtuPath, const std::string& colourBy, const std::string& title);
/// DIR/view.py for a `pack` folder: translucent sub-sphere glyphs and the bond network as tubes.
std::string writePackView(const std::string& dir, const std::string& title);

// ---- 3-D renders ---------------------------------------------------------------------------------
/// Why ParaView renders cannot be made here ("" = they can): pvbatch, xvfb-run (without $DISPLAY) and
/// ParaView's Python modules (the private copy unpacked by scripts/setup, or GRAINLAB_PV_PYTHON).
std::string paraviewRenderUnavailable();
struct RenderJob {
  std::string script;  ///< view script path
  std::string png;     ///< image to write
};
/// Runs every job's script in one pvbatch process (under xvfb-run when there is no display); returns
/// the PNGs that were written (atomically; failures are skipped and described in `log`).
std::vector<std::string> renderViewScripts(const std::vector<RenderJob>& jobs, std::string* log = nullptr);

// ---- reports -------------------------------------------------------------------------------------
struct RunReportOptions {
  bool plots = true;    ///< gnuplot figures (skipped with a note when gnuplot is absent)
  bool renders = true;  ///< ParaView renders of the view scripts (skipped with a note when unavailable;
                        ///< also off when GRAINLAB_NO_RENDER is set)
};
/// Builds the report of any grainlab run folder (demo, simulate, weibull, track, xrd load-series,
/// diagnose, pack, imaging outputs): writes the figures it can make from the files there into
/// RUN_DIR/figures/, renders the view scripts, and writes RUN_DIR/report.html (a diagnose folder
/// keeps its own report.html: the summary goes to RUN_DIR/run_report.html). Returns the report path.
/// Io error when RUN_DIR does not exist or holds nothing grainlab wrote.
std::string buildAnyRunReport(const std::string& runDir, const RunReportOptions& o = {});

// ---- commands added with the outputs (registered by their module's register function) -------------
/// `grainlab xrd load-series` (cmd_xrd_load_series.cpp), added to the `xrd` command.
void registerXrdLoadSeries(CLI::App& xrd);

}  // namespace grainlab::cli
