#include <cmath>
#include <cstdint>
#include <numbers>

#include "grainlab/dem/bond_law.h"

namespace grainlab::dem {

void ForceBuffer::resize(std::size_t n) {
  for (auto* v : {&fx, &fy, &fz, &tx, &ty, &tz}) v->assign(n, 0.0);
}
void ForceBuffer::clear() {
  for (auto* v : {&fx, &fy, &fz, &tx, &ty, &tz}) std::fill(v->begin(), v->end(), 0.0);
}

ParamSet ParallelBondLaw::declare() {
  return ParamSet({{"moment_factor", "", 1.0, 0, 1, "beta: moment-contribution factor in sigma_max / tau_max (Itasca)"}},
                  "parallel_bond");
}

ParallelBondLaw::ParallelBondLaw(const ParamSet& p) : mParams(p), mBeta(p["moment_factor"]) {}

namespace {
// The bond loop works in blocks of kBlock intact bonds: (1) the indices of intact bonds are
// collected without branches (a broken bond costs one byte read), (2) particle and bond data are
// gathered into small aligned arrays, (3) the Potyondy–Cundall update runs as one branch-free loop
// over the block that the compiler vectorises (parallel and contact bonds differ only in the
// coefficients selected per bond), (4) breaks are handled and forces scattered in bond order.
// The order of the force sums per particle is the bond order, so results stay deterministic.
constexpr int kBlock = 32;

struct alignas(64) BondBlock {
  // gathered input
  double dx[kBlock], dy[kBlock], dz[kBlock];     // x_j − x_i
  double ri[kBlock], rj[kBlock];
  double vx[kBlock], vy[kBlock], vz[kBlock];     // v_j − v_i
  double wix[kBlock], wiy[kBlock], wiz[kBlock];
  double wjx[kBlock], wjy[kBlock], wjz[kBlock];
  double R[kBlock], kn[kBlock], ks[kBlock], par[kBlock];
  // state in / out
  double fn[kBlock], fsx[kBlock], fsy[kBlock], fsz[kBlock];
  double mn[kBlock], msx[kBlock], msy[kBlock], msz[kBlock];
  // output
  double nx[kBlock], ny[kBlock], nz[kBlock], ai[kBlock];
  double Fx[kBlock], Fy[kBlock], Fz[kBlock];
  double Tix[kBlock], Tiy[kBlock], Tiz[kBlock];
  double Tjx[kBlock], Tjy[kBlock], Tjz[kBlock];
  double sig[kBlock], tau[kBlock];
};

/// Rotates (a, b, c) into the plane ⊥ n keeping its magnitude (a zero vector stays zero).
inline void rotateIntoPlane(double& a, double& b, double& c, double nx, double ny, double nz) {
  const double m2 = a * a + b * b + c * c;
  const double d = a * nx + b * ny + c * nz;
  a -= d * nx; b -= d * ny; c -= d * nz;
  const double p2 = a * a + b * b + c * c;
  // s = sqrt(m2 / p2), or 1 when the projection vanished (p2 = 0); arithmetic selects, no branch
  const double zero = static_cast<double>(p2 == 0);
  const double s = (1.0 - zero) * std::sqrt(m2 / (p2 + zero)) + zero;
  a *= s; b *= s; c *= s;
}

/// Step (3): the branch-free update of one block (vectorised: no gathers, no aliasing).
__attribute__((target_clones("avx2", "default"))) void updateBlock(BondBlock& k, int n, double dt, double beta) {
  const double pi = std::numbers::pi;
#pragma omp simd
  for (int q = 0; q < n; ++q) {
    const double dx = k.dx[q], dy = k.dy[q], dz = k.dz[q];
    const double L = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double il = 1.0 / L;
    const double nx = dx * il, ny = dy * il, nz = dz * il;
    double fsx = k.fsx[q], fsy = k.fsy[q], fsz = k.fsz[q];
    double msx = k.msx[q], msy = k.msy[q], msz = k.msz[q];
    rotateIntoPlane(fsx, fsy, fsz, nx, ny, nz);
    rotateIntoPlane(msx, msy, msz, nx, ny, nz);
    const double ri = k.ri[q], rj = k.rj[q];
    const double ai = ri + 0.5 * (L - ri - rj);  // x_c = x_i + ai n
    const double aj = ai - L;                    // x_c = x_j + aj n
    const double wix = k.wix[q], wiy = k.wiy[q], wiz = k.wiz[q];
    const double wjx = k.wjx[q], wjy = k.wjy[q], wjz = k.wjz[q];
    // v_rel = (v_j + ω_j × aj n) − (v_i + ω_i × ai n)
    const double vrx = k.vx[q] + aj * (wjy * nz - wjz * ny) - ai * (wiy * nz - wiz * ny);
    const double vry = k.vy[q] + aj * (wjz * nx - wjx * nz) - ai * (wiz * nx - wix * nz);
    const double vrz = k.vz[q] + aj * (wjx * ny - wjy * nx) - ai * (wix * ny - wiy * nx);
    const double vn = vrx * nx + vry * ny + vrz * nz;
    const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
    const double thx = (wjx - wix) * dt, thy = (wjy - wiy) * dt, thz = (wjz - wiz) * dt;
    const double thn = thx * nx + thy * ny + thz * nz;
    const double tsx = thx - thn * nx, tsy = thy - thn * ny, tsz = thz - thn * nz;
    // section: parallel bond A = πR², I = πR⁴/4, J = 2I; contact bond: forces only (A ≡ 1, I = J = 0)
    const double pf = k.par[q];  // 1 parallel, 0 contact bond (exact selects: x·1 + 0, x·0 + 1)
    const double R = k.R[q];
    const double Ap = pi * R * R, Ip = 0.25 * pi * R * R * R * R;
    const double A = pf * Ap + (1.0 - pf), I = pf * Ip, J = 2 * I;
    const double kn = k.kn[q], ks = k.ks[q];
    const double knA = kn * A, ksA = ks * A;
    const double fn = k.fn[q] + -knA * vn * dt;
    fsx -= ksA * vtx * dt; fsy -= ksA * vty * dt; fsz -= ksA * vtz * dt;
    const double mn = k.mn[q] - ks * J * thn;
    msx -= kn * I * tsx; msy -= kn * I * tsy; msz -= kn * I * tsz;
    const double fsm = std::sqrt(fsx * fsx + fsy * fsy + fsz * fsz);
    const double msm = std::sqrt(msx * msx + msy * msy + msz * msz);
    const double Is = pf * Ip + (1.0 - pf), Js = 2 * Is;  // moment terms vanish for contact bonds
    const double bend = pf * (beta * msm * R / Is);
    const double twist = pf * (beta * std::abs(mn) * R / Js);
    k.sig[q] = -fn / A + bend;
    k.tau[q] = fsm / A + twist;
    k.fn[q] = fn; k.fsx[q] = fsx; k.fsy[q] = fsy; k.fsz[q] = fsz;
    k.mn[q] = mn; k.msx[q] = msx; k.msy[q] = msy; k.msz[q] = msz;
    k.nx[q] = nx; k.ny[q] = ny; k.nz[q] = nz; k.ai[q] = ai;
    // force and moment on j; torques about the centres: t_j = aj n × F + M, t_i = −ai n × F − M
    const double Fx = fn * nx + fsx, Fy = fn * ny + fsy, Fz = fn * nz + fsz;
    const double Mx = mn * nx + msx, My = mn * ny + msy, Mz = mn * nz + msz;
    const double cx = ny * Fz - nz * Fy, cy = nz * Fx - nx * Fz, cz = nx * Fy - ny * Fx;
    k.Fx[q] = Fx; k.Fy[q] = Fy; k.Fz[q] = Fz;
    k.Tjx[q] = aj * cx + Mx; k.Tjy[q] = aj * cy + My; k.Tjz[q] = aj * cz + Mz;
    k.Tix[q] = -ai * cx - Mx; k.Tiy[q] = -ai * cy - My; k.Tiz[q] = -ai * cz - Mz;
  }
}

/// Steps (2)–(4) for the intact bonds idx[0, n).
void processBlock(const Particles& p, Bonds& B, const std::int32_t* idx, int n, double dt, double beta,
                  BondBlock& k, ForceBuffer& out, std::vector<BondBreakEvent>& breaks) {
  // gathers in several short loops: each keeps its few base pointers in registers
  const std::int32_t* BI = B.i.data(); const std::int32_t* BJ = B.j.data();
  std::int32_t I[kBlock], J[kBlock];
  for (int q = 0; q < n; ++q) { I[q] = BI[idx[q]]; J[q] = BJ[idx[q]]; }
  {
    const double* X = p.x.data(); const double* Y = p.y.data(); const double* Z = p.z.data();
    const double* RA = p.radius.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t i = I[q], j = J[q];
      k.dx[q] = X[j] - X[i]; k.dy[q] = Y[j] - Y[i]; k.dz[q] = Z[j] - Z[i];
      k.ri[q] = RA[i]; k.rj[q] = RA[j];
    }
  }
  {
    const double* VX = p.vx.data(); const double* VY = p.vy.data(); const double* VZ = p.vz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t i = I[q], j = J[q];
      k.vx[q] = VX[j] - VX[i]; k.vy[q] = VY[j] - VY[i]; k.vz[q] = VZ[j] - VZ[i];
    }
  }
  {
    const double* WX = p.wx.data(); const double* WY = p.wy.data(); const double* WZ = p.wz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t i = I[q], j = J[q];
      k.wix[q] = WX[i]; k.wiy[q] = WY[i]; k.wiz[q] = WZ[i];
      k.wjx[q] = WX[j]; k.wjy[q] = WY[j]; k.wjz[q] = WZ[j];
    }
  }
  {
    const double* BR = B.radius.data(); const double* KN = B.kn.data(); const double* KS = B.ks.data();
    const BondKind* KD = B.kind.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      k.R[q] = BR[b]; k.kn[q] = KN[b]; k.ks[q] = KS[b];
      k.par[q] = KD[b] == BondKind::Parallel ? 1.0 : 0.0;
    }
  }
  {
    const double* FN = B.fn.data(); const double* FX = B.fsx.data(); const double* FY = B.fsy.data();
    const double* FZ = B.fsz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      k.fn[q] = FN[b]; k.fsx[q] = FX[b]; k.fsy[q] = FY[b]; k.fsz[q] = FZ[b];
    }
  }
  {
    const double* MN = B.mn.data(); const double* MX = B.msx.data(); const double* MY = B.msy.data();
    const double* MZ = B.msz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      k.mn[q] = MN[b]; k.msx[q] = MX[b]; k.msy[q] = MY[b]; k.msz[q] = MZ[b];
    }
  }
  updateBlock(k, n, dt, beta);
  // breaks (rare) first: a breaking bond is zeroed and gives no force (its lane is marked)
  bool brk[kBlock];
  int nbrk = 0;
  {
    const double* SC = B.sigmaC.data(); const double* TC = B.tauC.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      brk[q] = (k.sig[q] >= SC[b]) | (k.tau[q] >= TC[b]);
      nbrk += brk[q];
    }
  }
  if (nbrk > 0) [[unlikely]] {
    for (int q = 0; q < n; ++q) {
      if (!brk[q]) continue;
      const std::int32_t b = idx[q];
      BondBreakEvent e;
      e.bond = b; e.i = I[q]; e.j = J[q]; e.agglomerate = B.agglomerate[b];
      e.mode = k.sig[q] >= B.sigmaC[b] ? BreakMode::Tension : BreakMode::Shear;
      e.position = p.position(I[q]) + k.ai[q] * Vec3(k.nx[q], k.ny[q], k.nz[q]);
      e.sigmaMax = k.sig[q]; e.tauMax = k.tau[q];
      breaks.push_back(e);
      B.broken[b] = 1;
      k.fn[q] = k.fsx[q] = k.fsy[q] = k.fsz[q] = k.mn[q] = k.msx[q] = k.msy[q] = k.msz[q] = 0;
      k.Fx[q] = k.Fy[q] = k.Fz[q] = k.Tix[q] = k.Tiy[q] = k.Tiz[q] = k.Tjx[q] = k.Tjy[q] = k.Tjz[q] = 0;
    }
  }
  {
    double* NX = B.nx.data(); double* NY = B.ny.data(); double* NZ = B.nz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      NX[b] = k.nx[q]; NY[b] = k.ny[q]; NZ[b] = k.nz[q];
    }
  }
  {
    double* FN = B.fn.data(); double* FX = B.fsx.data(); double* FY = B.fsy.data(); double* FZ = B.fsz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      FN[b] = k.fn[q]; FX[b] = k.fsx[q]; FY[b] = k.fsy[q]; FZ[b] = k.fsz[q];
    }
  }
  {
    double* MN = B.mn.data(); double* MX = B.msx.data(); double* MY = B.msy.data(); double* MZ = B.msz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t b = idx[q];
      MN[b] = k.mn[q]; MX[b] = k.msx[q]; MY[b] = k.msy[q]; MZ[b] = k.msz[q];
    }
  }
  // forces in bond order (j then i, as before): a broken lane adds exact zeros, which change nothing
  {
    double* fx = out.fx.data(); double* fy = out.fy.data(); double* fz = out.fz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t i = I[q], j = J[q];
      fx[j] += k.Fx[q]; fy[j] += k.Fy[q]; fz[j] += k.Fz[q];
      fx[i] -= k.Fx[q]; fy[i] -= k.Fy[q]; fz[i] -= k.Fz[q];
    }
  }
  {
    double* tx = out.tx.data(); double* ty = out.ty.data(); double* tz = out.tz.data();
    for (int q = 0; q < n; ++q) {
      const std::int32_t i = I[q], j = J[q];
      tx[j] += k.Tjx[q]; ty[j] += k.Tjy[q]; tz[j] += k.Tjz[q];
      tx[i] += k.Tix[q]; ty[i] += k.Tiy[q]; tz[i] += k.Tiz[q];
    }
  }
}
}  // namespace

void ParallelBondLaw::compute(const Particles& p, Bonds& B, Index begin, Index end, double dt, ForceBuffer& out,
                              std::vector<BondBreakEvent>& breaks) const {
  BondBlock k;
  std::int32_t idx[kBlock];
  const std::uint8_t* broken = B.broken.data();
  Index b = begin;
  while (b < end) {
    int n = 0;
    // (1) intact bonds, without a branch per bond
    for (; b < end && n < kBlock; ++b) {
      idx[n] = static_cast<std::int32_t>(b);
      n += broken[b] == 0;
    }
    if (n > 0) processBlock(p, B, idx, n, dt, mBeta, k, out, breaks);
  }
}

void ParallelBondLaw::stiffness(const Bonds& B, Index b, double& kt, double& kr) const {
  if (B.kind[b] == BondKind::Parallel) {
    kt = B.kn[b] * B.area(b);
    kr = B.kn[b] * B.inertiaMoment(b);
  } else {
    kt = B.kn[b];
    kr = 0;
  }
}

double ParallelBondLaw::strainEnergy(const Bonds& B, Index b) const {
  if (B.broken[b]) return 0;
  const double fs2 = B.fsx[b] * B.fsx[b] + B.fsy[b] * B.fsy[b] + B.fsz[b] * B.fsz[b];
  if (B.kind[b] == BondKind::Contact)
    return (B.kn[b] > 0 ? 0.5 * B.fn[b] * B.fn[b] / B.kn[b] : 0) + (B.ks[b] > 0 ? 0.5 * fs2 / B.ks[b] : 0);
  const double A = B.area(b), I = B.inertiaMoment(b), J = B.polarMoment(b);
  const double ms2 = B.msx[b] * B.msx[b] + B.msy[b] * B.msy[b] + B.msz[b] * B.msz[b];
  double e = 0;
  if (B.kn[b] > 0) e += 0.5 * B.fn[b] * B.fn[b] / (B.kn[b] * A) + 0.5 * ms2 / (B.kn[b] * I);
  if (B.ks[b] > 0) e += 0.5 * fs2 / (B.ks[b] * A) + 0.5 * B.mn[b] * B.mn[b] / (B.ks[b] * J);
  return e;
}

}  // namespace grainlab::dem
