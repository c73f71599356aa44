// Diagnostic crushes of random BPM agglomerates (bench/RESULTS.md, dem-seed session 4): per agglomerate the
// failure strength, tension/shear breaks before the peak (and how many within 15 % of the height from a
// platen), and the mean share of each term of the strength criterion at the step before each break
// (sigF = -Fn/A, sigM = |Ms|R/I over sigma_c; tauF = |Fs|/A, tauM = |Mn|R/J over tau_c).
// Build (from the repository root, after building grainlab in BUILD):
//   g++ -std=c++20 -O2 -Icore/include -Isphere-packing/include -Icore/io/include -Idem/include $(pkg-config --cflags eigen3) \
//     bench/dem-seed/break_components.cpp -LBUILD/dem -LBUILD/sphere-packing -LBUILD/core -lgrainlab_dem -lgrainlab_packing \
//     -lgrainlab_io -lgrainlab_core -Wl,-rpath,$PWD/BUILD/dem:$PWD/BUILD/sphere-packing:$PWD/BUILD/core -o break_components
// Usage: break_components MODEL.toml N RMIN SEED [BETA=1] [LAW=0] ; LAW 1: the scalar copy of the parallel bond
// below, 2: with PFC3D's rotation of Fs, Ms about n by the mean spin, 3/4: without the twisting term in tau.
// Env MINR=1: sphere count from Rmin^3 (as grainlab weibull), else from the mean sphere volume.
// Model key specimen.close_bond_gaps (default 1 since session 5): packing::closeBondGaps before the overlap removal.
#include <cstdio>
#include <cstdlib>
#include <random>
#include <algorithm>
#include <cmath>
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/overlap_removal.h"
#include "grainlab/packing/bond_closure.h"
#include "grainlab/packing/shape.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"
#include "grainlab/dem/simulation.h"
#include "grainlab/dem/bond_law.h"
#include "grainlab/dem/single_particle.h"
#include "grainlab/dem/tracking.h"
using namespace grainlab;
using namespace grainlab::dem;

struct LawX final : public BondLaw {
  ParamSet mP = ParallelBondLaw::declare(); bool spin; double twist;
  LawX(bool s, double t) : spin(s), twist(t) {}
  const char* name() const override { return "lawx"; }
  const ParamSet& params() const override { return mP; }
  static void plane(double& a, double& b, double& c, double nx, double ny, double nz) {
    double m2 = a*a+b*b+c*c, d = a*nx+b*ny+c*nz; a -= d*nx; b -= d*ny; c -= d*nz; double p2 = a*a+b*b+c*c;
    if (p2 > 0) { double s = std::sqrt(m2/p2); a *= s; b *= s; c *= s; } }
  static void spinRot(double& a, double& b, double& c, double nx, double ny, double nz, double phi) {
    double cs = std::cos(phi), sn = std::sin(phi);
    double ux = ny*c - nz*b, uy = nz*a - nx*c, uz = nx*b - ny*a;
    a = a*cs + ux*sn; b = b*cs + uy*sn; c = c*cs + uz*sn; }
  void compute(const Particles& p, Bonds& B, Index begin, Index end, double dt, ForceBuffer& out, std::vector<BondBreakEvent>& breaks) const override {
    for (Index b = begin; b < end; ++b) {
      if (B.broken[b]) continue;
      int i = B.i[b], j = B.j[b];
      double dx = p.x[j]-p.x[i], dy = p.y[j]-p.y[i], dz = p.z[j]-p.z[i];
      double L = std::sqrt(dx*dx+dy*dy+dz*dz), il = 1.0/L, nx = dx*il, ny = dy*il, nz = dz*il;
      double fsx=B.fsx[b], fsy=B.fsy[b], fsz=B.fsz[b], msx=B.msx[b], msy=B.msy[b], msz=B.msz[b];
      plane(fsx,fsy,fsz,nx,ny,nz); plane(msx,msy,msz,nx,ny,nz);
      if (spin) { double phi = 0.5*((p.wx[i]+p.wx[j])*nx+(p.wy[i]+p.wy[j])*ny+(p.wz[i]+p.wz[j])*nz)*dt;
        spinRot(fsx,fsy,fsz,nx,ny,nz,phi); spinRot(msx,msy,msz,nx,ny,nz,phi); }
      double ri = p.radius[i], rj = p.radius[j], ai = ri + 0.5*(L-ri-rj), aj = ai - L;
      double wix=p.wx[i],wiy=p.wy[i],wiz=p.wz[i],wjx=p.wx[j],wjy=p.wy[j],wjz=p.wz[j];
      double vrx = p.vx[j]-p.vx[i] + aj*(wjy*nz-wjz*ny) - ai*(wiy*nz-wiz*ny);
      double vry = p.vy[j]-p.vy[i] + aj*(wjz*nx-wjx*nz) - ai*(wiz*nx-wix*nz);
      double vrz = p.vz[j]-p.vz[i] + aj*(wjx*ny-wjy*nx) - ai*(wix*ny-wiy*nx);
      double vn = vrx*nx+vry*ny+vrz*nz, vtx=vrx-vn*nx, vty=vry-vn*ny, vtz=vrz-vn*nz;
      double thx=(wjx-wix)*dt, thy=(wjy-wiy)*dt, thz=(wjz-wiz)*dt, thn=thx*nx+thy*ny+thz*nz;
      double tsx=thx-thn*nx, tsy=thy-thn*ny, tsz=thz-thn*nz;
      double R = B.radius[b], A = M_PI*R*R, I = 0.25*M_PI*R*R*R*R, J = 2*I, kn = B.kn[b], ks = B.ks[b];
      double fn = B.fn[b] - kn*A*vn*dt; fsx -= ks*A*vtx*dt; fsy -= ks*A*vty*dt; fsz -= ks*A*vtz*dt;
      double mn = B.mn[b] - ks*J*thn; msx -= kn*I*tsx; msy -= kn*I*tsy; msz -= kn*I*tsz;
      double fsm = std::sqrt(fsx*fsx+fsy*fsy+fsz*fsz), msm = std::sqrt(msx*msx+msy*msy+msz*msz);
      double sig = -fn/A + msm*R/I, tau = fsm/A + twist*std::abs(mn)*R/J;
      if (sig >= B.sigmaC[b] || tau >= B.tauC[b]) {
        BondBreakEvent e; e.bond=b; e.i=i; e.j=j; e.agglomerate=B.agglomerate[b];
        e.mode = sig >= B.sigmaC[b] ? BreakMode::Tension : BreakMode::Shear;
        e.position = p.position(i) + ai*Vec3(nx,ny,nz); e.sigmaMax=sig; e.tauMax=tau; breaks.push_back(e);
        B.broken[b]=1; B.fn[b]=B.fsx[b]=B.fsy[b]=B.fsz[b]=B.mn[b]=B.msx[b]=B.msy[b]=B.msz[b]=0; continue; }
      B.nx[b]=nx; B.ny[b]=ny; B.nz[b]=nz; B.fn[b]=fn; B.fsx[b]=fsx; B.fsy[b]=fsy; B.fsz[b]=fsz; B.mn[b]=mn; B.msx[b]=msx; B.msy[b]=msy; B.msz[b]=msz;
      double Fx=fn*nx+fsx, Fy=fn*ny+fsy, Fz=fn*nz+fsz, Mx=mn*nx+msx, My=mn*ny+msy, Mz=mn*nz+msz;
      double cx=ny*Fz-nz*Fy, cy=nz*Fx-nx*Fz, cz=nx*Fy-ny*Fx;
      out.fx[j]+=Fx; out.fy[j]+=Fy; out.fz[j]+=Fz; out.fx[i]-=Fx; out.fy[i]-=Fy; out.fz[i]-=Fz;
      out.tx[j]+=aj*cx+Mx; out.ty[j]+=aj*cy+My; out.tz[j]+=aj*cz+Mz; out.tx[i]+=-ai*cx-Mx; out.ty[i]+=-ai*cy-My; out.tz[i]+=-ai*cz-Mz;
    }
  }
  void stiffness(const Bonds& B, Index b, double& kt, double& kr) const override { kt = B.kn[b]*B.area(b); kr = B.kn[b]*B.inertiaMoment(b); }
  double strainEnergy(const Bonds&, Index) const override { return 0; }
};
int main(int argc, char** argv) {
  Model m = readModel(argv[1]);
  int N = atoi(argv[2]); double rmin = atof(argv[3]); std::uint64_t seed = atoll(argv[4]);
  double beta = argc > 5 ? atof(argv[5]) : 1.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ud(0.6e-3, 0.8e-3);
  for (int k = 0; k < N; ++k) {
    double d = ud(rng);
    packing::RandomPackingOptions ro; ro.rmin = rmin; ro.rmax = 1.2 * rmin; ro.seed = seed * 7919ULL + k + 1;
    if (getenv("MINR")) ro.countRule = packing::RandomCountRule::MinRadius;
    auto a = packing::packRandom(packing::sphereShape(0.5 * d), ro);
    if (m.get("specimen.close_bond_gaps") > 0) packing::closeBondGaps(a);  // session 5: bonds at contacts (default)
    packing::removeSubSphereOverlaps(a, packing::OverlapRemoval::PerSphere);
    Scene scene;
    Vec3 c = Vec3::Zero(); for (auto& p : a.centers) c += p; c /= a.size();
    double zlo = 1e9, zhi = -1e9;
    for (size_t i = 0; i < a.size(); ++i) {
      zlo = std::min(zlo, a.centers[i].z() - a.radii[i]); zhi = std::max(zhi, a.centers[i].z() + a.radii[i]);
      SphereSpec s; s.position = a.centers[i]; s.radius = a.radii[i]; s.density = 2650; s.agglomerate = 0; s.id = i;
      scene.particles.add(s);
    }
    const double E = m.get("bond.modulus");
    for (auto& b : a.bonds) {
      BondSpec s; s.i = b.i; s.j = b.j; s.kind = BondKind::Parallel; s.radiusMultiplier = m.get("bond.radius_multiplier");
      s.kn = bondStiffnessFromModulus(E, a.radii[b.i], a.radii[b.j]); s.ks = s.kn / m.get("bond.stiffness_ratio");
      s.agglomerate = 0; scene.bonds.add(s, scene.particles);
    }
    assignAgglomerateStrengths(scene.bonds, m.get("bond.tensile_strength_mean"), m.get("bond.tensile_strength_sd"),
                               m.get("bond.shear_strength_mean"), m.get("bond.shear_strength_sd"), seed * 1000003ULL + k);
    if (m.get("bond.correlated_strengths") > 0)
      correlateShearStrengths(scene.bonds, m.get("bond.tensile_strength_mean"), m.get("bond.tensile_strength_sd"),
                              m.get("bond.shear_strength_mean"), m.get("bond.shear_strength_sd"));
    const double sc = scene.bonds.sigmaC[0], tc = scene.bonds.tauC[0];
    auto wall = [&](Wall w) { w.friction = 0; w.kn = m.get("contact.wall_stiffness"); w.ks = w.kn / m.get("contact.stiffness_ratio"); return w; };
    Index bot = scene.addWall(wall(Wall::plane("bottom_platen", Vec3(c.x(), c.y(), zlo), Vec3::UnitZ(), WallRole::Platen)));
    Index top = scene.addWall(wall(Wall::plane("top_platen", Vec3(c.x(), c.y(), zhi), -Vec3::UnitZ(), WallRole::Platen)));
    RunOptions rop;
    Simulation sim(std::move(scene), makeContactLaw(m), makeSimulationOptions(m, rop));
    addModelEffects(sim, m);
    int lawx = argc > 6 ? atoi(argv[6]) : 0;  // 1 scalar, 2 scalar+spin, 3 no twist term, 4 spin + no twist
    if (lawx) sim.setBondLaw(std::make_unique<LawX>(lawx == 2 || lawx == 4, lawx >= 3 ? 0.0 : 1.0));
    if (beta != 1.0) { auto p = ParallelBondLaw::declare(); p.set("moment_factor", beta); sim.setBondLaw(std::make_unique<ParallelBondLaw>(p)); }
    sim.scene().walls[top].velocity = Vec3(0, 0, -0.02);
    sim.initialize();
    double peak = 0; std::size_t nAtPeak = 0; double h0 = zhi - zlo;
    Bonds prev = sim.scene().bonds;
    // components at break: sums over breaks before peak
    int nt = 0, ns = 0; double sF = 0, sM = 0, tF = 0, tM = 0; int nplat = 0;
    std::vector<int> modeAt; std::vector<double> tFrac, zrel;
    std::size_t seen = 0; long steps = 0;
    std::vector<Index> all(sim.scene().particles.size()); for (size_t q = 0; q < all.size(); ++q) all[q] = q;
    bool split = false; double vt = 0; for (double r : a.radii) vt += r*r*r;
    while (steps < 20000000) {
      prev.fn = sim.scene().bonds.fn; prev.fsx = sim.scene().bonds.fsx; prev.fsy = sim.scene().bonds.fsy; prev.fsz = sim.scene().bonds.fsz;
      prev.mn = sim.scene().bonds.mn; prev.msx = sim.scene().bonds.msx; prev.msy = sim.scene().bonds.msy; prev.msz = sim.scene().bonds.msz;
      sim.step(); ++steps;
      const auto& ev = sim.bondBreaks();
      for (; seen < ev.size(); ++seen) {
        const auto& e = ev[seen]; Index b = e.bond;
        double R = prev.radius[b], A = M_PI*R*R, I = M_PI*R*R*R*R/4, J = 2*I;
        double fs = std::sqrt(prev.fsx[b]*prev.fsx[b]+prev.fsy[b]*prev.fsy[b]+prev.fsz[b]*prev.fsz[b]);
        double ms = std::sqrt(prev.msx[b]*prev.msx[b]+prev.msy[b]*prev.msy[b]+prev.msz[b]*prev.msz[b]);
        modeAt.push_back(e.mode == BreakMode::Tension ? 0 : 1);
        zrel.push_back((e.position.z() - zlo) / h0);
        if (e.mode == BreakMode::Tension) { nt++; sF += -prev.fn[b]/A/sc; sM += ms*R/I/sc; }
        else { ns++; tF += fs/A/tc; tM += std::abs(prev.mn[b])*R/J/tc; }
      }
      const double f = sim.wallForces()[top].normalForce;
      if (f > peak) { peak = f; nAtPeak = ev.size(); }
      if (!split && steps % 50 == 0 && !ev.empty()) {
        std::vector<int> lab; int nc = bondComponents(sim.scene().bonds, all, lab);
        std::vector<double> vol(nc, 0.0); for (size_t q = 0; q < lab.size(); ++q) vol[lab[q]] += a.radii[q]*a.radii[q]*a.radii[q];
        split = *std::max_element(vol.begin(), vol.end()) < 0.75 * vt;
      }
      if (split && f < 0.5 * peak) break;
      double disp = h0 - (sim.scene().walls[top].point.z() - sim.scene().walls[bot].point.z());
      if (disp > 0.3 * d) break;
    }
    int ntp = 0, nsp = 0, nsplat = 0, ntplat = 0;
    for (size_t q = 0; q < nAtPeak; ++q) { bool pl = zrel[q] < 0.15 || zrel[q] > 0.85; if (modeAt[q]) { nsp++; nsplat += pl; } else { ntp++; ntplat += pl; } }
    printf("agg %d d %.3f mm n %zu sc %.0f MPa F %.2f N sigma %.1f MPa sigma/sc %.3f | before peak: tension %d (platen zone %d) shear %d (platen zone %d) | all: T %d S %d; tension sigF %.2f sigM %.2f; shear tauF %.2f tauM %.2f\n",
      k, d*1e3, a.size(), sc/1e6, peak, peak/(d*d)/1e6, peak/(d*d)/sc, ntp, ntplat, nsp, nsplat, nt, ns, nt? sF/nt:0, nt? sM/nt:0, ns? tF/ns:0, ns? tM/ns:0);
    fflush(stdout);
  }
}
