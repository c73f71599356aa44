#include "grainlab/dem/stability.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <unordered_map>

#include "grainlab/core/error.h"

namespace grainlab::dem {
namespace {

std::string g6(double v) { return fmt::format("{:.6g}", v); }

void requireSameSizes(std::size_t a, std::size_t b, std::size_t c) {
  if (a != b || a != c)
    throw Error(ErrorKind::Internal, fmt::format("stability check: {} centres, {} radii, {} ids", a, b, c));
}

}  // namespace

void checkGrainOverlaps(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                        const std::vector<std::int64_t>& ids, double maxRatio, const std::string& file) {
  requireSameSizes(centres.size(), radii.size(), ids.size());
  const std::size_t n = centres.size();
  if (n < 2) return;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!centres[i].allFinite() || !(radii[i] > 0) || !std::isfinite(radii[i])) return;  // other validators name these
    rmax = std::max(rmax, radii[i]);
  }
  // hashed cell grid of edge 2 rmax: every overlapping pair lies in neighbouring cells
  const double cell = 2 * rmax;
  auto key = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (static_cast<std::uint64_t>(i) * 73856093u) ^ (static_cast<std::uint64_t>(j) * 19349663u) ^
           (static_cast<std::uint64_t>(k) * 83492791u);
  };
  auto cellOf = [&](const Vec3& p) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(p.x() / cell)),
                                       static_cast<std::int64_t>(std::floor(p.y() / cell)),
                                       static_cast<std::int64_t>(std::floor(p.z() / cell))};
  };
  std::unordered_multimap<std::uint64_t, std::size_t> grid;
  grid.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto c = cellOf(centres[i]);
    grid.emplace(key(c[0], c[1], c[2]), i);
  }
  for (std::size_t i = 0; i < n; ++i) {
    auto c = cellOf(centres[i]);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto range = grid.equal_range(key(c[0] + dx, c[1] + dy, c[2] + dz));
          for (auto it = range.first; it != range.second; ++it) {
            const std::size_t j = it->second;
            if (j <= i) continue;
            const double ov = radii[i] + radii[j] - (centres[i] - centres[j]).norm();
            const double rmin = std::min(radii[i], radii[j]);
            if (ov > maxRatio * rmin)
              throwValue(file, fmt::format("grains {} and {}", ids[i], ids[j]), g6(ov / rmin),
                         fmt::format("the two grains overlap by {:.3g} of the smaller radius ({:.6g} m): the scan is not a "
                                     "physical packing (wrong radius column or units, duplicated grain?)",
                                     ov / rmin, ov),
                         fmt::format("an overlap <= {} of the smaller radius", g6(maxRatio)));
          }
        }
  }
}

void checkGrainsInsideCylinder(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                               const std::vector<std::int64_t>& ids, double cylRadius, double zmin, double zmax,
                               double maxRatio, const std::string& file) {
  requireSameSizes(centres.size(), radii.size(), ids.size());
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Vec3& c = centres[i];
    const double r = radii[i];
    if (!c.allFinite() || !(r > 0)) continue;
    const double rho = std::hypot(c.x(), c.y());
    struct Side {
      const char* wall;
      double penetration;
    } sides[3] = {{"mould wall (specimen.radius)", rho + r - cylRadius},
                  {"bottom platen (specimen.bottom_z)", zmin - (c.z() - r)},
                  {"top platen (specimen.bottom_z + height)", c.z() + r - zmax}};
    for (const auto& s : sides)
      if (s.penetration > maxRatio * r)
        throwValue(file, fmt::format("grain {}", ids[i]), fmt::format("({}, {}, {}) r {}", g6(c.x()), g6(c.y()), g6(c.z()), g6(r)),
                   fmt::format("the grain crosses the {} by {:.3g} of its radius: the scan and the specimen geometry in "
                               "experiment.json disagree (units, origin or axis?)",
                               s.wall, s.penetration / r),
                   fmt::format("grains inside the specimen (penetration <= {} r)", g6(maxRatio)));
  }
}

void checkGrainsInsideBox(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                          const std::vector<std::int64_t>& ids, const Vec3& lo, const Vec3& hi, double maxRatio,
                          const std::string& file) {
  requireSameSizes(centres.size(), radii.size(), ids.size());
  static const char* axes[3] = {"x", "y", "z"};
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Vec3& c = centres[i];
    const double r = radii[i];
    if (!c.allFinite() || !(r > 0)) continue;
    for (int a = 0; a < 3; ++a) {
      const double pLo = lo[a] - (c[a] - r), pHi = c[a] + r - hi[a];
      if (std::max(pLo, pHi) > maxRatio * r)
        throwValue(file, fmt::format("grain {}", ids[i]), fmt::format("({}, {}, {}) r {}", g6(c.x()), g6(c.y()), g6(c.z()), g6(r)),
                   fmt::format("the grain crosses the specimen.{} wall ({} axis) by {:.3g} of its radius: the scan and the "
                               "specimen geometry in experiment.json disagree",
                               pLo > pHi ? "min" : "max", axes[a], std::max(pLo, pHi) / r),
                   fmt::format("grains inside the specimen (penetration <= {} r)", g6(maxRatio)));
    }
  }
}

void checkWallPenetration(const Simulation& sim, double maxRatio) {
  const Scene& sc = sim.scene();
  const Particles& P = sc.particles;
  for (std::size_t w = 0; w < sc.walls.size(); ++w) {
    const Wall& W = sc.walls[w];
    if (!sim.wallActive(static_cast<Index>(w))) continue;  // out of the force loop (Simulation::setWallActive)
    for (std::size_t k = 0; k < P.size(); ++k) {
      double ov = 0;
      Vec3 n, cp;
      const double r = P.radius[k];
      if (!W.distance(Vec3(P.x[k], P.y[k], P.z[k]), r, 0.0, ov, n, cp)) continue;
      if (ov > maxRatio * r)
        throw Error(Error::Info{
            ErrorKind::Unstable, {}, fmt::format("particle {}", P.id[k]), g6(ov / r),
            fmt::format("particle id {} penetrates wall '{}' by {:.3g} of its radius at t = {} s (step {}): the wall contact "
                        "is too soft for the load or the wall moves too fast; raise the contact stiffness "
                        "(contact.normal_stiffness / contact_modulus), lower the loading rate or the time step",
                        P.id[k], W.name, ov / r, g6(sim.time()), sim.stepCount()),
            fmt::format("a wall overlap <= {} r", g6(maxRatio))});
    }
  }
}

void checkWallSpeeds(const Simulation& sim, double maxFraction) {
  const Scene& sc = sim.scene();
  const Particles& P = sc.particles;
  if (P.size() == 0 || !(sim.timestep() > 0)) return;
  double rmin = std::numeric_limits<double>::infinity();
  for (double r : P.radius) rmin = std::min(rmin, r);
  const double dt = sim.timestep();
  for (const Wall& W : sc.walls) {
    if (W.servo.enabled) continue;  // servo walls are rate-limited by their own gain
    const double speed = std::max(W.velocity.norm(), std::abs(W.radialVelocity));
    if (!std::isfinite(speed))
      throw Error(Error::Info{ErrorKind::Unstable, {}, fmt::format("wall '{}'.velocity", W.name), g6(speed),
                              "non-finite wall velocity", "a finite velocity"});
    if (speed * dt > maxFraction * rmin)
      throw Error(Error::Info{
          ErrorKind::Unstable, {}, fmt::format("wall '{}'.velocity", W.name), g6(speed),
          fmt::format("wall '{}' moves {:.3g} of the smallest particle radius ({} m) per step (|v| = {} m/s, dt = {} s): "
                      "the particles cannot follow; lower the loading rate (loading.axial_strain_rate or "
                      "time.strain_rate) or the time step",
                      W.name, speed * dt / rmin, g6(rmin), g6(speed), g6(dt)),
          fmt::format("|v| <= {} m/s", g6(maxFraction * rmin / dt))});
  }
}

void checkLoadingSpeed(const Simulation& sim, double speed, double maxFraction, const std::string& field,
                       const std::string& value, const std::string& file) {
  const Particles& P = sim.scene().particles;
  if (P.size() == 0 || !(sim.timestep() > 0)) return;
  double rmin = std::numeric_limits<double>::infinity();
  for (double r : P.radius) rmin = std::min(rmin, r);
  const double dt = sim.timestep();
  if (!std::isfinite(speed) || std::abs(speed) * dt > maxFraction * rmin)
    throw Error(Error::Info{
        ErrorKind::Unstable, file, field, value,
        fmt::format("the platen would move {:.3g} of the smallest particle radius ({} m) per time step (|v| = {} m/s, "
                    "dt = {} s): the particles cannot follow; lower the strain rate (or time.density_scaling) so that the "
                    "platen speed is at most {} m/s",
                    std::abs(speed) * dt / rmin, g6(rmin), g6(std::abs(speed)), g6(dt), g6(maxFraction * rmin / dt)),
        fmt::format("platen travel per step <= {} r_min", g6(maxFraction))});
}

void StabilityMonitor::begin(const Simulation& sim) {
  const EnergyReport e = sim.energy();
  mInitial = e.kineticTranslational + e.kineticRotational + e.contactStrain + e.bondStrain;
  mGravity0 = e.gravitational;
  mWallWork = 0;
  mGravityReleased = 0;
  mPreviousKinetic = e.kineticTranslational + e.kineticRotational;
  mGrowing = 0;
  mWallVelocity.clear();
  mWallRadialVelocity.clear();
  for (const Wall& W : sim.scene().walls) {
    mWallVelocity.push_back(W.velocity);
    mWallRadialVelocity.push_back(W.radialVelocity);
  }
  mStarted = true;
}

std::vector<double> StabilityMonitor::saveState() const {
  // layout: started, initial, wall work, gravity released, gravity at start, previous KE, counter,
  // wall count W, then W × (vx, vy, vz, radial velocity)
  std::vector<double> s{mStarted ? 1.0 : 0.0, mInitial,  mWallWork, mGravityReleased, mGravity0, mPreviousKinetic,
                        static_cast<double>(mGrowing), static_cast<double>(mWallVelocity.size())};
  for (std::size_t w = 0; w < mWallVelocity.size(); ++w) {
    s.push_back(mWallVelocity[w].x());
    s.push_back(mWallVelocity[w].y());
    s.push_back(mWallVelocity[w].z());
    s.push_back(w < mWallRadialVelocity.size() ? mWallRadialVelocity[w] : 0.0);
  }
  return s;
}

void StabilityMonitor::restoreState(const std::vector<double>& s) {
  if (s.empty()) return;  // a checkpoint written before the monitor kept state: keep the fresh reference
  const auto bad = [&](const std::string& why) {
    throwFormat("checkpoint", "stages/stability", fmt::format("{} values", s.size()), "does not fit the stability monitor state", why);
  };
  if (s.size() < 8) bad("at least 8 values (stability monitor state)");
  const double nw = s[7];
  if (!(nw >= 0) || nw != std::floor(nw) || s.size() != 8 + 4 * static_cast<std::size_t>(nw))
    bad("8 + 4 x wall count values (stability monitor state)");
  mStarted = s[0] != 0;
  mInitial = s[1];
  mWallWork = s[2];
  mGravityReleased = s[3];
  mGravity0 = s[4];
  mPreviousKinetic = s[5];
  mGrowing = static_cast<int>(s[6]);
  const auto n = static_cast<std::size_t>(nw);
  mWallVelocity.assign(n, Vec3::Zero());
  mWallRadialVelocity.assign(n, 0.0);
  for (std::size_t w = 0; w < n; ++w) {
    mWallVelocity[w] = Vec3(s[8 + 4 * w], s[9 + 4 * w], s[10 + 4 * w]);
    mWallRadialVelocity[w] = s[11 + 4 * w];
  }
}

void StabilityMonitor::run(Simulation& sim) {
  if (!mStarted) {
    begin(sim);
    if (mLimits.interval > 0) checkWallSpeeds(sim, mLimits.maxWallStepFraction);
  }
  // wall work of this step with the velocities the walls moved with (servo updates apply next step)
  const auto& F = sim.wallForces();
  const auto& walls = sim.scene().walls;
  const double dt = sim.timestep();
  if (mWallVelocity.size() != walls.size()) {  // walls added after the start: restart the bookkeeping
    mWallVelocity.resize(walls.size(), Vec3::Zero());
    mWallRadialVelocity.resize(walls.size(), 0.0);
  }
  for (std::size_t w = 0; w < walls.size() && w < F.size(); ++w) {
    mWallWork += std::abs(F[w].force.dot(mWallVelocity[w])) * dt + std::abs(F[w].normalForce * mWallRadialVelocity[w]) * dt;
    mWallVelocity[w] = walls[w].velocity;
    mWallRadialVelocity[w] = walls[w].radialVelocity;
  }
  if (mLimits.interval <= 0 || (sim.stepCount() + 1) % mLimits.interval != 0) return;
  checkWallPenetration(sim, mLimits.maxWallOverlapRatio);
  checkWallSpeeds(sim, mLimits.maxWallStepFraction);
  const EnergyReport e = sim.energy();
  mGravityReleased = std::max(mGravityReleased, mGravity0 - e.gravitational);
  const double ke = e.kineticTranslational + e.kineticRotational;
  const double bound = suppliedEnergyBound();
  // a blow-up is energy from nothing that persists: above the balance bound at `blowupChecks`
  // consecutive checks (energyFactor <= 0 disables the test, e.g. with forces outside the bookkeeping)
  const bool above = mLimits.energyFactor > 0 && ke > mLimits.energyFactor * bound + mLimits.energyFloor;
  mGrowing = above ? mGrowing + 1 : 0;
  mPreviousKinetic = ke;
  if (!std::isfinite(ke) || mGrowing >= std::max(1, mLimits.blowupChecks)) {
    // name the particle with the largest kinetic energy
    const Particles& P = sim.scene().particles;
    std::size_t worst = 0;
    double kmax = -1;
    for (std::size_t k = 0; k < P.size(); ++k) {
      const double kk = 0.5 * P.mass[k] * (P.vx[k] * P.vx[k] + P.vy[k] * P.vy[k] + P.vz[k] * P.vz[k]);
      if (!(kk <= kmax)) {
        kmax = kk;
        worst = k;
      }
    }
    throw Error(Error::Info{
        ErrorKind::Unstable, {}, "kinetic_energy", g6(ke),
        fmt::format("kinetic energy blow-up at t = {} s (step {}): {} J is more than {} x the {} J the "
                    "system held at the start plus the work done on it by the walls and gravity; fastest particle id {} ({} J). The time step "
                    "({} s) is too large for the stiffness or a force law is unstable: lower time.safety or the time step, "
                    "raise density scaling, or add damping",
                    g6(sim.time()), sim.stepCount(), g6(ke), g6(mLimits.energyFactor), g6(bound),
                    P.size() ? P.id[worst] : -1, g6(kmax), g6(dt)),
        fmt::format("<= {} J", g6(mLimits.energyFactor * bound))});
  }
}

StabilityMonitor& installStabilityMonitor(Simulation& sim, const StabilityLimits& limits) {
  auto m = std::make_unique<StabilityMonitor>(limits);
  StabilityMonitor& ref = *m;
  sim.insertStage("record", std::move(m));
  if (sim.initialized()) {
    ref.begin(sim);
    if (limits.interval > 0) checkWallSpeeds(sim, limits.maxWallStepFraction);
  }
  return ref;
}

}  // namespace grainlab::dem
