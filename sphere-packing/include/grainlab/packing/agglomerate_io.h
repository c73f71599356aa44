/// @file agglomerate_io.h
/// @brief Agglomerate files: spheres.csv (`x,y,z,radius`, m, the volume's physical frame),
/// bonds.csv (`i,j`, zero-based rows of spheres.csv), agglomerate.h5 and agglomerate.vtp (ParaView:
/// sub-sphere centres as points with a "radius" array, bonds as lines). All writes are atomic.
///
/// agglomerate.h5 layout: group /agglomerate with attributes kind ("cubic"/"hcp"/"random"), grain_id,
/// and the fidelity numbers (grain_volume, lattice_volume, sphere_volume, volume_error,
/// hausdorff_distance, mean_surface_distance, density_factor, components_before, spheres_dropped,
/// bonds_added); table /agglomerate/spheres (x, y, z, radius in m); table /agglomerate/bonds
/// (i, j, radius_multiplier); array /agglomerate/coordination_histogram; root provenance.
#pragma once
#include <string>

#include "grainlab/packing/agglomerate.h"

namespace grainlab::packing {

/// Writes spheres.csv and bonds.csv into `dir` (created if missing).
void writeAgglomerateCsv(const std::string& dir, const Agglomerate& agg);
/// Writes agglomerate.h5 into `dir`.
void writeAgglomerateH5(const std::string& dir, const Agglomerate& agg);
/// Writes agglomerate.vtp into `dir`.
void writeAgglomerateVtp(const std::string& dir, const Agglomerate& agg);
/// All four files.
void writeAgglomerate(const std::string& dir, const Agglomerate& agg);

/// Reads spheres.csv (+ bonds.csv when `bondsCsv` is not empty); validates columns, finiteness,
/// positive radii and bond indices (Format / Value errors naming file, row and value).
Agglomerate readAgglomerateCsv(const std::string& spheresCsv, const std::string& bondsCsv = {});
/// Reads agglomerate.h5 as written by writeAgglomerateH5 (spheres, bonds, kind, grain id).
Agglomerate readAgglomerateH5(const std::string& path);

}  // namespace grainlab::packing
