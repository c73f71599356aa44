// `grainlab pack`: agglomerate of sub-spheres (cubic / hcp / random) from a grain mask or one label.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include "commands.h"
#include "outputs.h"
#include "grainlab/core/error.h"
#include "grainlab/io/volume_io.h"
#include "grainlab/packing/agglomerate_io.h"
#include "grainlab/packing/cubic.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/shape.h"

namespace grainlab::cli {
namespace {

struct PackArgs {
  std::string input;
  std::int64_t grain = -1;
  bool grainGiven = false;
  std::string packing = "hcp";
  double radius = 0;
  std::string outDir;
  std::string orientation = "principal";
  std::string keep = "centre";
  std::string fix = "reconnect";
  double minVolumeFraction = 0.5;
  double gap = 0.02;
  double bondMultiplier = 1.0;
  int levels = 1;
  int factor = 3;
  int boundaryLayers = 1;
  double rmaxOverRmin = 1.2;
  std::uint64_t seed = 1;
  double voxelSize = 0;
  bool noFidelity = false;
};

packing::ConnectivityFix parseFix(const std::string& s) {
  if (s == "reconnect") return packing::ConnectivityFix::Reconnect;
  if (s == "drop") return packing::ConnectivityFix::DropSmall;
  if (s == "none") return packing::ConnectivityFix::None;
  throw Error({ErrorKind::Usage, {}, "--fix", s, "unknown connectivity fix", "reconnect, drop or none"});
}

/// Reads the input as a label volume (integer voxels) or a grey mask (> 0.5 is grain).
LabelVolume readInput(const PackArgs& a) {
  io::VolumeReadOptions ro;
  ro.maxBytes = static_cast<std::uint64_t>(globals().maxMemoryGiB * double(1ull << 30));
  if (a.voxelSize > 0) ro.voxelSize = a.voxelSize;
  io::VolumeInfo info = io::probeVolume(a.input, ro);
  const bool integer = info.type != io::VoxelType::F32 && info.type != io::VoxelType::F64;
  if (integer) return io::readLabels(a.input, ro);
  Volume<float> g = io::readVolumeF(a.input, ro);
  io::requireFiniteVolume(g, a.input);  // a NaN voxel is neither grain nor pore: refuse rather than guess
  LabelVolume l = g.like<std::int32_t>(0);
  for (std::size_t n = 0; n < g.size(); ++n) l[n] = g[n] > 0.5f ? 1 : 0;
  return l;
}

void runPack(const PackArgs& a) {
  LabelVolume labels = readInput(a);
  std::int32_t id = 0;
  if (a.grainGiven) {
    id = static_cast<std::int32_t>(a.grain);
  } else {
    std::set<std::int32_t> ids;
    for (std::int32_t v : labels.values()) {
      if (v != 0) ids.insert(v);
      if (ids.size() > 1) break;
    }
    if (ids.empty()) throwValue(a.input, "voxels", "all zero", "the volume holds no grain voxel", "a mask or label volume with a grain");
    if (ids.size() > 1) {
      throw Error({ErrorKind::Usage, a.input, "--grain", "", "the volume holds several labels; choose one",
                   "--grain ID"});
    }
    id = *ids.begin();
  }
  packing::Agglomerate agg;
  const packing::ConnectivityFix fix = parseFix(a.fix);
  if (a.packing == "cubic") {
    if (a.radius > 0) {
      throw Error({ErrorKind::Usage, {}, "--radius", fmt::format("{}", a.radius),
                   "cubic packing takes the voxel size as sphere diameter", "no --radius with --packing cubic"});
    }
    packing::CubicOptions o;
    o.levels = a.levels;
    o.factor = a.factor;
    o.boundaryLayers = a.boundaryLayers;
    o.bondGapTolerance = a.gap;
    o.bondRadiusMultiplier = a.bondMultiplier;
    o.fix = fix;
    o.computeFidelity = !a.noFidelity;
    agg = packing::packCubic(labels, id, o);
  } else if (a.packing == "hcp") {
    packing::Shape shape = packing::labelShape(labels, id, a.input);
    packing::HcpOptions o;
    o.radius = a.radius > 0 ? a.radius : packing::defaultHcpRadius(shape);
    if (a.orientation == "principal") {
      o.orientation = packing::Orientation::PrincipalAxes;
    } else if (a.orientation == "fixed") {
      o.orientation = packing::Orientation::Fixed;
    } else {
      throw Error({ErrorKind::Usage, {}, "--orientation", a.orientation, "unknown orientation", "principal or fixed"});
    }
    if (a.keep == "centre" || a.keep == "center") {
      o.keep = packing::KeepRule::CentreInside;
    } else if (a.keep == "volume") {
      o.keep = packing::KeepRule::VolumeInside;
    } else {
      throw Error({ErrorKind::Usage, {}, "--keep", a.keep, "unknown keep rule", "centre or volume"});
    }
    o.minVolumeFraction = a.minVolumeFraction;
    o.bondGapTolerance = a.gap;
    o.bondRadiusMultiplier = a.bondMultiplier;
    o.fix = fix;
    o.computeFidelity = !a.noFidelity;
    agg = packing::packHcp(shape, o);
    agg.grainId = id;
  } else if (a.packing == "random") {
    packing::Shape shape = packing::labelShape(labels, id, a.input);
    packing::RandomPackingOptions o;
    o.rmin = a.radius > 0 ? a.radius : packing::defaultHcpRadius(shape);
    o.rmax = o.rmin * a.rmaxOverRmin;
    o.seed = a.seed;
    o.bondGapTolerance = a.gap;
    o.bondRadiusMultiplier = a.bondMultiplier;
    o.fix = fix;
    agg = packing::packRandom(shape, o);
    agg.grainId = id;
    if (!a.noFidelity) packing::computeFidelity(agg, shape);
  } else {
    throw Error({ErrorKind::Usage, {}, "--packing", a.packing, "unknown packing", "cubic, hcp or random"});
  }
  packing::writeAgglomerate(a.outDir, agg);
  writePackView(a.outDir, fmt::format("{} agglomerate of grain {}: sub-spheres (translucent) and bonds",
                                      packing::packingKindName(agg.kind), id));  // DIR/view.py (outputs.h)
  if (!globals().quiet) {
    const packing::Fidelity& f = agg.fidelity;
    std::printf("%s agglomerate of grain %d: %zu spheres, %zu bonds, mean coordination %.2f\n",
                packing::packingKindName(agg.kind), id, agg.size(), agg.bonds.size(), f.meanCoordination);
    std::printf("volume error %.4f (lattice convention), Hausdorff %.4g m, mean surface distance %.4g m, density factor %.4f\n",
                f.volumeError, f.hausdorffDistance, f.meanSurfaceDistance, f.densityFactor);
    if (f.componentsBefore > 1) {
      std::printf("connectivity: %d components before fix (%s): %d spheres dropped, %d bonds added\n", f.componentsBefore,
                  a.fix.c_str(), f.spheresDropped, f.bondsAdded);
    }
    std::printf("wrote %s/{agglomerate.h5, agglomerate.vtp, spheres.csv, bonds.csv}\n", a.outDir.c_str());
  }
}

}  // namespace

void registerPacking(CLI::App& app) {
  auto args = std::make_shared<PackArgs>();
  CLI::App* pack = app.add_subcommand(
      "pack",
      "Build a bonded-sphere agglomerate of one grain (cubic, hcp or random BPM packing) and write "
      "DIR/agglomerate.h5, DIR/agglomerate.vtp, DIR/spheres.csv (x,y,z,radius; m) and DIR/bonds.csv (i,j)");
  pack->add_option("MASK_OR_LABELS", args->input, "grain mask or label volume (any format grainlab reads)")
      ->required()
      ->check(CLI::ExistingPath);
  pack->add_option_function<std::int64_t>(
          "--grain", [args](std::int64_t v) { args->grain = v; args->grainGiven = true; },
          "label id of the grain (needed when the volume holds several labels)");
  pack->add_option("--packing", args->packing, "cubic | hcp | random (default hcp)")
      ->check(CLI::IsMember({"cubic", "hcp", "random"}));
  pack->add_option("--radius", args->radius,
                   "sub-sphere radius in m (hcp; random: Rmin). Default: 10 spheres across the grain's smallest width")
      ->check(CLI::PositiveNumber);
  pack->add_option("--out", args->outDir, "output directory")->required();
  pack->add_option("--orientation", args->orientation, "hcp lattice: principal (grain axes) | fixed (volume axes)");
  pack->add_option("--keep", args->keep, "hcp keep rule: centre (centre inside) | volume (volume fraction inside)");
  pack->add_option("--min-volume-fraction", args->minVolumeFraction, "hcp --keep volume: fraction needed (0,1]");
  pack->add_option("--fix", args->fix, "connectivity fix: reconnect (bridge bonds) | drop (keep largest part) | none");
  pack->add_option("--gap", args->gap, "bond gap tolerance as a fraction of the smaller radius (default 0.02)")
      ->check(CLI::NonNegativeNumber);
  pack->add_option("--bond-radius-multiplier", args->bondMultiplier, "parallel-bond radius multiplier stored per bond")
      ->check(CLI::PositiveNumber);
  pack->add_option("--levels", args->levels, "cubic: coarsening levels (0 = one sphere per voxel; default 1)");
  pack->add_option("--factor", args->factor, "cubic: coarse block edge in voxels of the finer level (default 3)");
  pack->add_option("--boundary-layers", args->boundaryLayers, "cubic: voxel layers kept at voxel size (default 1)");
  pack->add_option("--rmax-over-rmin", args->rmaxOverRmin, "random: Rmax / Rmin (default 1.2)")->check(CLI::Range(1.0, 10.0));
  pack->add_option("--seed", args->seed, "random: generator seed (default 1)");
  pack->add_option("--voxel-size", args->voxelSize, "voxel size in m when the file states none")->check(CLI::PositiveNumber);
  pack->add_flag("--no-fidelity", args->noFidelity, "skip the surface-distance measures (faster)");
  pack->callback([args] { runPack(*args); });
}

}  // namespace grainlab::cli
