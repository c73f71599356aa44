/// @file dem_force_case.h
/// @brief Internal to fusion/: a force-inversion problem with its truth read off a running DEM
/// simulation (used by the lattice case, synthetic_case.cpp, and the oedometer case, oedometer_case.cpp).
#pragma once
#include <cstddef>
#include <vector>

#include "grainlab/dem/simulation.h"
#include "grainlab/fusion/synthetic_case.h"

namespace grainlab::fusion::detail {

/// Largest net contact force on a particle over the mean contact force magnitude (1e300 without
/// contacts): the relaxation criterion of the DEM-made truth.
double contactImbalance(const std::vector<dem::ContactInfo>& contacts, std::size_t nParticles);

/// Grains (centroid, radius, sphere volume, Love–Weber stress from the true forces), contacts
/// (particle–particle: force on j; particle–wall: boundary = wall index), true forces, one boundary
/// load per wall (sigma 1e-6 × the largest wall load) and the imbalance of the current state.
/// `steps` is left 0.
SyntheticForceCase forceCaseFromSimulation(const dem::Simulation& sim);

}  // namespace grainlab::fusion::detail
