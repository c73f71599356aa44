#include "grainlab/dem/integrator.h"

#include <cmath>

namespace grainlab::dem {

namespace {
inline double dampF(double f, double v, double a) {
  // F − α |F| sign(v), without branches: the sign of a velocity component flips at random in a
  // dense packing, and the mispredicted branches cost more than the rest of the half kick.
  // Bit-identical to the branching form (x·1, x·(−1) and x − 0 are exact).
  const double sg = static_cast<double>((v > 0) - (v < 0));
  return f - a * std::abs(f) * sg;
}

/// Half kick v += dt/2 F/m' (with local damping); returns the damping work.
inline double halfKick(Particles& p, const IntegratorOptions& o, Index k) {
  const double h = 0.5 * o.dt, a = o.localDamping, s = o.densityScaling;
  const std::uint8_t fix = p.fixed[k];
  double fx = p.fx[k], fy = p.fy[k], fz = p.fz[k];
  double tx = p.tx[k], ty = p.ty[k], tz = p.tz[k];
  double work = 0;
  if (a > 0) {
    const double gx = dampF(fx, p.vx[k], a), gy = dampF(fy, p.vy[k], a), gz = dampF(fz, p.vz[k], a);
    const double hx = dampF(tx, p.wx[k], a), hy = dampF(ty, p.wy[k], a), hz = dampF(tz, p.wz[k], a);
    work = ((fx - gx) * p.vx[k] + (fy - gy) * p.vy[k] + (fz - gz) * p.vz[k] + (tx - hx) * p.wx[k] +
            (ty - hy) * p.wy[k] + (tz - hz) * p.wz[k]) * h;
    fx = gx; fy = gy; fz = gz; tx = hx; ty = hy; tz = hz;
  }
  const double im = h / (s * p.mass[k]), ii = h / (s * p.inertia[k]);
  if (!(fix & FixVx)) p.vx[k] += fx * im;
  if (!(fix & FixVy)) p.vy[k] += fy * im;
  if (!(fix & FixVz)) p.vz[k] += fz * im;
  if (!(fix & FixWx)) p.wx[k] += tx * ii;
  if (!(fix & FixWy)) p.wy[k] += ty * ii;
  if (!(fix & FixWz)) p.wz[k] += tz * ii;
  return work;
}
}  // namespace

double integratePredict(Particles& p, const IntegratorOptions& o, Index begin, Index end) {
  const double dt = o.dt;
  double work = 0;
  for (Index k = begin; k < end; ++k) {
    work += halfKick(p, o, k);
    p.x[k] += p.vx[k] * dt;
    p.y[k] += p.vy[k] * dt;
    p.z[k] += p.vz[k] * dt;
    const double wx = p.wx[k], wy = p.wy[k], wz = p.wz[k];
    if (wx != 0 || wy != 0 || wz != 0) {
      const double h = 0.5 * dt;
      const double qw = p.qw[k], qx = p.qx[k], qy = p.qy[k], qz = p.qz[k];
      // dq = 0.5 (0, ω) ⊗ q  (ω in the global frame)
      const double nw = qw + h * (-wx * qx - wy * qy - wz * qz);
      const double nx = qx + h * (wx * qw + wy * qz - wz * qy);
      const double ny = qy + h * (-wx * qz + wy * qw + wz * qx);
      const double nz = qz + h * (wx * qy - wy * qx + wz * qw);
      const double inv = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
      p.qw[k] = nw * inv; p.qx[k] = nx * inv; p.qy[k] = ny * inv; p.qz[k] = nz * inv;
    }
  }
  return work;
}

double integrateCorrect(Particles& p, const IntegratorOptions& o, Index begin, Index end) {
  double work = 0;
  for (Index k = begin; k < end; ++k) work += halfKick(p, o, k);
  return work;
}

}  // namespace grainlab::dem
