/// @file fusion_io.h
/// @brief CSV and VTK input/output of the fusion module (grain tables, diffraction grain lists,
/// matches, contact-force problems and solutions, force networks as VTK polydata lines).
///
/// CSV layouts (header line, numbers; grain/contact index = row order):
///  - CT grains:    id,x,y,z,volume
///  - XRD grains:   id,x,y,z, intensity or ring_0..ring_k, [completeness], [layer], [u11..u33]
///  - force grains: x,y,z,volume, s_xx,s_yy,s_zz,s_xy,s_xz,s_yz (Pa, compression positive),
///                  [sd_xx..sd_yz] (diagonal stress covariance), [radius]
///  - contacts:     a,b,boundary,px,py,pz,nx,ny,nz (b = -1 for a boundary contact; n into grain a)
///  - loads:        boundary,fx,fy,fz,[sx,sy,sz] (force exerted by the grains on the boundary, N)
/// writeMatchCsv / writeForcesCsv write HDF5 instead when the path ends in .h5/.hdf5: the same table as
/// group /matches or /contact_forces (one float64 dataset per column, io::H5File::writeTable).
#pragma once
#include <string>
#include <vector>

#include "grainlab/fusion/contact_forces.h"
#include "grainlab/fusion/matching.h"

namespace grainlab::fusion {

std::vector<CtGrain> readCtGrainsCsv(const std::string& path);
std::vector<XrdGrain> readXrdGrainsCsv(const std::string& path);
void writeMatchCsv(const std::string& path, const std::vector<CtGrain>& ct, const std::vector<XrdGrain>& xrd,
                   const MatchResult& r);
/// side 0 = CT, 1 = diffraction
void writeUnmatchedCsv(const std::string& path, const std::vector<CtGrain>& ct, const std::vector<XrdGrain>& xrd,
                       const MatchResult& r);

std::vector<ForceGrain> readForceGrainsCsv(const std::string& path);
std::vector<ForceContact> readContactsCsv(const std::string& path, std::size_t grainCount);
std::vector<BoundaryLoad> readLoadsCsv(const std::string& path);
void writeForceGrainsCsv(const std::string& path, const std::vector<ForceGrain>& grains);
void writeContactsCsv(const std::string& path, const std::vector<ForceContact>& contacts);
void writeLoadsCsv(const std::string& path, const std::vector<BoundaryLoad>& loads);
/// Per contact: a,b,fx,fy,fz,fn,ft,|f|,sd_fn,identifiable,null_fraction[,boot_sd_fn]
void writeForcesCsv(const std::string& path, const std::vector<ForceContact>& contacts, const ForceSolution& s);
/// Force network: one line per contact (grain a centroid -> grain b centroid, or -> contact point for
/// boundary contacts), cell arrays force (N, vector), force_magnitude, normal_force, identifiable.
void writeForceNetworkVtp(const std::string& path, const std::vector<ForceGrain>& grains,
                          const std::vector<ForceContact>& contacts, const std::vector<Vec3>& forces,
                          const std::vector<std::uint8_t>& identifiable = {});

}  // namespace grainlab::fusion
