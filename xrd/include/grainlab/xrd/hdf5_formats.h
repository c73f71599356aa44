/// @file hdf5_formats.h
/// @brief Spots and grain strain results in HDF5 (through grainlab::io::H5File tables): "/spots" with columns
/// grain,h,k,l,tth,eta,omega (degrees),dety,detz (pixels) and attribute wavelength_angstrom; "/grains" with
/// id, strain [exx..eyz], their standard deviations, n_used and attribute sign_convention.
#pragma once
#include <grainlab/xrd/simulate.h>
#include <grainlab/xrd/strain_fit.h>

#include <string>
#include <vector>

namespace grainlab::xrd {

void writeSpotsH5(const std::string& path, const std::vector<Spot>& spots, double wavelength);
/// Reads "/spots"; `wavelength` (angstrom) receives the attribute if non-null. Errors name file and column.
std::vector<Spot> readSpotsH5(const std::string& path, double* wavelength = nullptr);

struct GrainStrainRecord {
  int id = 0;
  StrainFitResult fit;
};
/// "/grains": all results must share one sign convention (Value error otherwise).
void writeGrainStrainsH5(const std::string& path, const std::vector<GrainStrainRecord>& grains);

}  // namespace grainlab::xrd
