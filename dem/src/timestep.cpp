#include "grainlab/dem/timestep.h"

#include <cmath>
#include <sstream>

#include "grainlab/core/error.h"

namespace grainlab::dem {

double inertialNumber(double strainRate, double meanDiameter, double density, double pressure) {
  requireInRange(pressure, 1e-300, 1e300, "pressure");
  return std::abs(strainRate) * meanDiameter * std::sqrt(density / pressure);
}

void checkInertialNumber(double strainRate, double meanDiameter, double density, double densityScaling,
                         double pressure, double limit) {
  const double I = inertialNumber(strainRate, meanDiameter, density * densityScaling, pressure);
  if (I > limit) {
    std::ostringstream s;
    s << "inertial number " << I << " exceeds the quasi-static limit " << limit << " (strain rate " << strainRate
      << " 1/s, density scaling " << densityScaling << ", pressure " << pressure
      << " Pa): lower the loading rate or the density scaling";
    throw Error({ErrorKind::Unstable, "", "density_scaling", std::to_string(densityScaling), s.str(),
                 "inertial number <= " + std::to_string(limit)});
  }
}

}  // namespace grainlab::dem
