#include "grainlab/dem/integrator.h"

#include <cmath>
#include <cstdint>

namespace grainlab::dem {

// The half kicks run in blocks of kBlock particles as branch-free loops that the compiler vectorises
// (fixed DOFs, local damping and the "not rotating" case are arithmetic selects: x·1 + 0 and x·0 + y
// are exact, so every value is bit-identical to the branching form). The damping work of a block is
// summed afterwards in particle order, as the scalar loop did.
namespace {
constexpr int kBlock = 256;

inline double dampF(double f, double v, double a) {
  // F − α |F| sign(v): the sign of a velocity component flips at random in a dense packing
  // (quiet comparisons only: an ordered < or > may trap and would stop the loop from vectorising)
  const double sg = std::copysign(1.0, v) * static_cast<double>(v != 0);
  return f - a * std::abs(f) * sg;
}

inline double freeDof(std::uint8_t fix, std::uint8_t flag) { return static_cast<double>((fix & flag) == 0); }

/// Half kick of particles [b, b + n) (plus, when `drift`, x ← x + dt v and the quaternion update);
/// work[q] receives each particle's local-damping work.
template <bool Damped, bool Drift>
__attribute__((always_inline)) inline void kickBlock(Particles& p, const IntegratorOptions& o, Index b, int n,
                                                     double* work) {
  const double h = 0.5 * o.dt, a = o.localDamping, s = o.densityScaling, dt = o.dt;
  double* __restrict vx = p.vx.data() + b; double* __restrict vy = p.vy.data() + b;
  double* __restrict vz = p.vz.data() + b;
  double* __restrict wx = p.wx.data() + b; double* __restrict wy = p.wy.data() + b;
  double* __restrict wz = p.wz.data() + b;
  const double* __restrict fxp = p.fx.data() + b; const double* __restrict fyp = p.fy.data() + b;
  const double* __restrict fzp = p.fz.data() + b;
  const double* __restrict txp = p.tx.data() + b; const double* __restrict typ = p.ty.data() + b;
  const double* __restrict tzp = p.tz.data() + b;
  const double* __restrict m = p.mass.data() + b; const double* __restrict in = p.inertia.data() + b;
  const std::uint8_t* __restrict fixed = p.fixed.data() + b;
#pragma omp simd
  for (int q = 0; q < n; ++q) {
    const std::uint8_t fix = fixed[q];
    double fx = fxp[q], fy = fyp[q], fz = fzp[q], tx = txp[q], ty = typ[q], tz = tzp[q];
    if constexpr (Damped) {
      const double gx = dampF(fx, vx[q], a), gy = dampF(fy, vy[q], a), gz = dampF(fz, vz[q], a);
      const double hx = dampF(tx, wx[q], a), hy = dampF(ty, wy[q], a), hz = dampF(tz, wz[q], a);
      work[q] = ((fx - gx) * vx[q] + (fy - gy) * vy[q] + (fz - gz) * vz[q] + (tx - hx) * wx[q] +
                 (ty - hy) * wy[q] + (tz - hz) * wz[q]) * h;
      fx = gx; fy = gy; fz = gz; tx = hx; ty = hy; tz = hz;
    } else {
      work[q] = 0;
    }
    const double im = h / (s * m[q]), ii = h / (s * in[q]);
    vx[q] += (fx * im) * freeDof(fix, FixVx);
    vy[q] += (fy * im) * freeDof(fix, FixVy);
    vz[q] += (fz * im) * freeDof(fix, FixVz);
    wx[q] += (tx * ii) * freeDof(fix, FixWx);
    wy[q] += (ty * ii) * freeDof(fix, FixWy);
    wz[q] += (tz * ii) * freeDof(fix, FixWz);
  }
  if constexpr (Drift) {
    double* __restrict x = p.x.data() + b; double* __restrict y = p.y.data() + b;
    double* __restrict z = p.z.data() + b;
    double* __restrict qw = p.qw.data() + b; double* __restrict qx = p.qx.data() + b;
    double* __restrict qy = p.qy.data() + b; double* __restrict qz = p.qz.data() + b;
#pragma omp simd
    for (int q = 0; q < n; ++q) {
      x[q] += vx[q] * dt;
      y[q] += vy[q] * dt;
      z[q] += vz[q] * dt;
      const double ox = wx[q], oy = wy[q], oz = wz[q];
      // dq = 0.5 (0, ω) ⊗ q  (ω in the global frame); a sphere that does not rotate keeps q exactly
      const double rot = static_cast<double>((ox != 0) | (oy != 0) | (oz != 0));
      const double w0 = qw[q], x0 = qx[q], y0 = qy[q], z0 = qz[q];
      const double nw = w0 + h * (-ox * x0 - oy * y0 - oz * z0);
      const double nx = x0 + h * (ox * w0 + oy * z0 - oz * y0);
      const double ny = y0 + h * (-ox * z0 + oy * w0 + oz * x0);
      const double nz = z0 + h * (ox * y0 - oy * x0 + oz * w0);
      const double inv = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
      const double keep = 1.0 - rot;
      qw[q] = rot * (nw * inv) + keep * w0;
      qx[q] = rot * (nx * inv) + keep * x0;
      qy[q] = rot * (ny * inv) + keep * y0;
      qz[q] = rot * (nz * inv) + keep * z0;
    }
  }
}

template <bool Drift>
__attribute__((target_clones("avx2", "default"))) double kickRange(Particles& p, const IntegratorOptions& o,
                                                                  Index begin, Index end) {
  double work = 0;
  double w[kBlock];
  for (Index b = begin; b < end; b += kBlock) {
    const int n = static_cast<int>(std::min<Index>(kBlock, end - b));
    if (o.localDamping > 0) kickBlock<true, Drift>(p, o, b, n, w);
    else kickBlock<false, Drift>(p, o, b, n, w);
    for (int q = 0; q < n; ++q) work += w[q];  // particle order, as before
  }
  return work;
}
}  // namespace

double integratePredict(Particles& p, const IntegratorOptions& o, Index begin, Index end) {
  return kickRange<true>(p, o, begin, end);
}

double integrateCorrect(Particles& p, const IntegratorOptions& o, Index begin, Index end) {
  return kickRange<false>(p, o, begin, end);
}

}  // namespace grainlab::dem
