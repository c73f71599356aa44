// Flexible membrane of bonded spheres (seed ch. 9): construction, membrane-grain contact law,
// confining-pressure effect, enclosed volume. Equations in membrane.h and docs/dem-scenarios.md.
#include "grainlab/dem/membrane.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <unordered_map>

#include "grainlab/core/error.h"
#include "grainlab/dem/scene.h"
#include "grainlab/dem/simulation.h"

namespace grainlab::dem {

namespace {
constexpr double kPi = std::numbers::pi;
std::string num(double v) { return fmt::format("{:.6g}", v); }
}  // namespace

// ------------------------------------------------------------------------------------ geometry

std::vector<std::array<int, 3>> MembraneMesh::triangles() const {
  std::vector<std::array<int, 3>> t;
  if (rows < 2 || perRow < 3) return t;
  t.reserve(static_cast<std::size_t>(2 * (rows - 1) * perRow));
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c < perRow; ++c) {
      const int a = static_cast<int>(node(r, c)), b = static_cast<int>(node(r, c + 1));
      const int u = static_cast<int>(node(r + 1, diagRight(r, c))), v = static_cast<int>(node(r + 1, diagRight(r, c) + 1));
      t.push_back({a, b, u});  // both outward (counter-clockwise seen from outside)
      t.push_back({u, b, v});
    }
  return t;
}

MembraneMesh membraneSpecs(const MembraneOptions& o, Index firstIndex, std::vector<SphereSpec>& spheres,
                           std::vector<BondSpec>& bonds) {
  spheres.clear();
  bonds.clear();
  const std::string src = "membrane";
  auto positive = [&](double v, const char* field) {
    if (!(v > 0) || !std::isfinite(v)) throwValue(src, field, num(v), "must be positive and finite", "> 0");
  };
  positive(o.sphereRadius, "sphere_radius");
  positive(o.specimenRadius, "specimen_radius");
  positive(o.density, "sphere_density");
  if (!(o.zTop > o.zBottom)) throwValue(src, "z_top", num(o.zTop), "the top platen must be above the bottom platen", "> " + num(o.zBottom));
  if (!(o.bondKn >= 0) || !(o.bondKs >= 0) || !std::isfinite(o.bondKn) || !std::isfinite(o.bondKs) || o.bondKn + o.bondKs <= 0)
    throwValue(src, "bond_kn", num(o.bondKn) + "/" + num(o.bondKs), "bond stiffnesses must be >= 0, finite, not both 0", "kn > 0");
  positive(o.bondStrength, "bond_strength");
  if (o.rowSpacing < 0 || !std::isfinite(o.rowSpacing)) throwValue(src, "row_spacing", num(o.rowSpacing), "must be >= 0", ">= 0 (0: 2 r_m)");
  if (o.perRow < 0) throwValue(src, "spheres_per_row", std::to_string(o.perRow), "must be >= 0", ">= 0 (0: touching)");
  const double rm = o.sphereRadius;
  const double Rc = o.specimenRadius + rm;
  const int N = o.perRow > 0 ? o.perRow : std::max(6, static_cast<int>(std::lround(2 * kPi * Rc / (2 * rm))));
  if (N < 6) throwValue(src, "spheres_per_row", std::to_string(N), "a membrane needs at least 6 spheres per row", ">= 6");
  const double gap = o.platenGap < 0 ? 0.1 * rm : o.platenGap;
  const double z0 = o.zBottom + rm + gap, z1 = o.zTop - rm - gap;
  const double h0 = o.rowSpacing > 0 ? o.rowSpacing : 2 * rm;
  if (!(z1 - z0 >= 2 * h0 * 0.999))
    throwValue(src, "sphere_radius", num(rm), "specimen too short for three membrane rows of this radius and spacing",
               "height >= " + num(4 * h0 + 2 * gap) + " m");
  const int rows = std::max(3, static_cast<int>(std::lround((z1 - z0) / h0)) + 1);
  const double h = (z1 - z0) / (rows - 1);

  MembraneMesh m;
  m.rows = rows;
  m.perRow = N;
  m.sphereRadius = rm;
  m.rowSpacing = h;
  m.platenGap = gap;
  m.axisPoint = Vec3(o.axisPoint.x(), o.axisPoint.y(), 0);
  m.ids.resize(static_cast<std::size_t>(rows) * N);
  spheres.resize(m.ids.size());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < N; ++c) {
      const double th = 2 * kPi * (c + 0.5 * (r & 1)) / N;
      SphereSpec s;
      s.position = Vec3(o.axisPoint.x() + Rc * std::cos(th), o.axisPoint.y() + Rc * std::sin(th), z0 + r * h);
      s.radius = rm;
      s.density = o.density;
      s.fixed = (r == 0 || r == rows - 1) ? FixAll : FixRotation;
      const std::size_t n = m.node(r, c);
      // user id: firstId + node, else the engine index it will get (as Scene::addSphere / addParticles)
      s.id = o.firstId >= 0 ? o.firstId + static_cast<std::int64_t>(n) : firstIndex + static_cast<std::int64_t>(n);
      spheres[n] = s;
      m.ids[n] = s.id;
    }
  BondSpec b;
  b.kind = BondKind::Contact;
  b.kn = o.bondKn;
  b.ks = o.bondKs;
  b.tensileStrength = o.bondStrength;
  b.shearStrength = o.bondStrength;
  b.agglomerate = -1;
  auto link = [&](std::size_t p, std::size_t q) {
    b.i = firstIndex + static_cast<Index>(p);
    b.j = firstIndex + static_cast<Index>(q);
    bonds.push_back(b);
  };
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < N; ++c) {
      link(m.node(r, c), m.node(r, c + 1));
      if (r + 1 < rows) {
        link(m.node(r, c), m.node(r + 1, m.diagLeft(r, c)));
        link(m.node(r, c), m.node(r + 1, m.diagRight(r, c)));
      }
    }
  return m;
}

MembraneMesh addMembrane(Scene& scene, const MembraneOptions& o) {
  std::vector<SphereSpec> spheres;
  std::vector<BondSpec> bonds;
  MembraneMesh m = membraneSpecs(o, static_cast<Index>(scene.particles.size()), spheres, bonds);
  for (const SphereSpec& s : spheres) scene.addSphere(s);
  m.bonds.reserve(bonds.size());
  for (const BondSpec& b : bonds) m.bonds.push_back(scene.addBond(b));
  return m;
}

MembraneMesh installMembrane(Simulation& sim, const MembraneOptions& o) {
  std::vector<SphereSpec> spheres;
  std::vector<BondSpec> bonds;
  const Index n0 = static_cast<Index>(sim.scene().particles.size());
  const Index b0 = static_cast<Index>(sim.scene().bonds.size());
  MembraneMesh m = membraneSpecs(o, n0, spheres, bonds);
  sim.addParticles(spheres, bonds);  // bonds incremental from zero: stress-free in the installed shape
  m.bonds.resize(bonds.size());
  for (std::size_t k = 0; k < bonds.size(); ++k) m.bonds[k] = b0 + static_cast<Index>(k);
  return m;
}

// ------------------------------------------------------------------------------- contact law

MembraneContactLaw::MembraneContactLaw(std::unique_ptr<ContactLaw> grainLaw, double membraneRadius, double kn, double ks,
                                       double mu, double membraneKn)
    : mBase(std::move(grainLaw)), mRm(membraneRadius), mKn(kn), mKs(ks), mMu(mu), mKnMM(membraneKn) {
  if (!mBase) throw Error(ErrorKind::Value, "MembraneContactLaw: a grain contact law is required");
  mParams = ParamSet({{"membrane_radius", "m", membraneRadius, 1e-12, 1e300, "radius identifying membrane spheres", false},
                      {"normal_stiffness", "N/m", kn, 1e-12, 1e300, "membrane-grain normal stiffness"},
                      {"shear_stiffness", "N/m", ks, 0, 1e300, "membrane-grain shear stiffness"},
                      {"friction", "", mu, 0, 100, "membrane-grain Coulomb friction"},
                      {"membrane_stiffness", "N/m", membraneKn, 0, 1e300, "membrane-membrane overlap repulsion (0: none)"}},
                     "membrane_contact");
}

void MembraneContactLaw::compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const {
  const bool ma = in.wall == nullptr && isMembrane(in.ra), mb = isMembrane(in.rb);
  if (!ma && !mb) {
    mBase->compute(in, h, out);
    return;
  }
  if (ma && mb) {  // two membrane spheres: bonds carry the force; overlap repelled with mKnMM (no shear)
    const double fn = mKnMM * in.overlap;
    out.force = fn * in.normal;
    out.fnElastic = fn;
    out.kn = mKnMM;
    out.ks = 0;
    out.friction = 0;
    out.sliding = false;
    h = ContactHistory{};
    return;
  }
  const Vec3& n = in.normal;
  const double fn = mKn * in.overlap;
  const double vn = in.vrel.dot(n);
  const Vec3 vt = in.vrel - vn * n;
  // incremental shear, rotated into the current tangent plane, Coulomb cap
  Vec3 fs(h.fs[0], h.fs[1], h.fs[2]);
  const double m0 = fs.norm();
  fs -= fs.dot(n) * n;
  if (m0 > 0 && fs.norm() > 0) fs *= m0 / fs.norm();
  fs -= mKs * vt * in.dt;
  const double limit = mMu * fn;
  bool sliding = false;
  if (fs.norm() > limit) {
    fs *= fs.norm() > 0 ? limit / fs.norm() : 0.0;
    sliding = true;
  }
  h.fs[0] = fs.x(); h.fs[1] = fs.y(); h.fs[2] = fs.z();
  out.force = fn * n + fs;
  out.fnElastic = fn;
  out.kn = mKn;
  out.ks = mKs;
  out.friction = mMu;
  out.sliding = sliding;
}

double MembraneContactLaw::normalStiffness(double ra, double rb, double overlap, const Wall* wall) const {
  const bool ma = wall == nullptr && ra > 0 && isMembrane(ra), mb = isMembrane(rb);
  if (ma && mb) return mKnMM;
  if (ma || mb) return mKn;
  return mBase->normalStiffness(ra, rb, overlap, wall);
}
double MembraneContactLaw::shearStiffness(double ra, double rb, double overlap, const Wall* wall) const {
  const bool ma = wall == nullptr && ra > 0 && isMembrane(ra), mb = isMembrane(rb);
  if (ma && mb) return 0.0;
  if (ma || mb) return mKs;
  return mBase->shearStiffness(ra, rb, overlap, wall);
}
double MembraneContactLaw::strainEnergy(const ContactInput& in, const ContactHistory& h) const {
  const bool ma = in.wall == nullptr && isMembrane(in.ra), mb = isMembrane(in.rb);
  if (!ma && !mb) return mBase->strainEnergy(in, h);
  if (ma && mb) return 0.5 * mKnMM * in.overlap * in.overlap;
  const double fn = mKn * in.overlap;
  const double fs2 = h.fs[0] * h.fs[0] + h.fs[1] * h.fs[1] + h.fs[2] * h.fs[2];
  return 0.5 * fn * fn / mKn + (mKs > 0 ? 0.5 * fs2 / mKs : 0.0);
}

// ------------------------------------------------------------------------------------ effect

ParamSet MembranePressureEffect::declare() {
  return ParamSet({{"pressure", "Pa", 0.0, -1e10, 1e10, "cell pressure on the membrane (negative: internal pressure, outward)"},
                   {"direction", "", 0.0, 0, 1, "0: horizontal radial (seed); 1: normal of the neighbours' quadrilateral", false},
                   {"inner_surface", "", 1.0, 0, 1, "1: area on the grain-contact surface (rho - r_m)/rho; 0: at the sphere centres", false},
                   {"diagonal_tension_only", "", 0.0, 0, 1,
                    "1: the row-to-row membrane bonds carry tension only (no compression, no shear); 0: full contact bonds (seed)",
                    false},
                   {"in_plane_shear", "", 0.0, 0, 1,
                    "1: the membrane bonds' shear forces act in the membrane's tangent plane only (no out-of-plane shear "
                    "stiffness, as a membrane); 0: full 3D shear springs (seed's PFC contact bonds)",
                    false}},
                  "membrane_pressure");
}

MembranePressureEffect::MembranePressureEffect(const ParamSet& p)
    : mParams(p),
      mPressure(p["pressure"]),
      mDirection(static_cast<int>(std::lround(p["direction"]))),
      mInner(static_cast<int>(std::lround(p["inner_surface"]))),
      mDiagonalTensionOnly(static_cast<int>(std::lround(p["diagonal_tension_only"]))),
      mInPlaneShear(static_cast<int>(std::lround(p["in_plane_shear"]))) {}

void MembranePressureEffect::attach(MembraneMesh mesh, Index bottomPlaten, Index topPlaten) {
  mMesh = std::move(mesh);
  mBottom = bottomPlaten;
  mTop = topPlaten;
  mIndex.clear();
}

void MembranePressureEffect::setup(Simulation& sim) {
  mIndex.clear();
  if (mMesh.size() == 0) return;
  const Particles& P = sim.scene().particles;
  std::unordered_map<std::int64_t, Index> byId;
  byId.reserve(P.size());
  for (std::size_t k = 0; k < P.size(); ++k) byId[P.id[k]] = static_cast<Index>(k);
  mIndex.resize(mMesh.size());
  for (std::size_t n = 0; n < mMesh.size(); ++n) {
    auto it = byId.find(mMesh.ids[n]);
    if (it == byId.end())
      throwValue("membrane", "particle id", std::to_string(mMesh.ids[n]), "membrane sphere not in the scene", "an id of addMembrane");
    mIndex[n] = it->second;
    if (P.radius[it->second] != mMesh.sphereRadius)
      throwValue("membrane", "particle id", std::to_string(mMesh.ids[n]), "radius differs from the membrane's", num(mMesh.sphereRadius));
  }
  const auto nw = static_cast<Index>(sim.scene().walls.size());
  if (mBottom >= nw || mTop >= nw) throwValue("membrane", "platen", std::to_string(std::max(mBottom, mTop)), "no such wall");
  mContactForce.assign(mMesh.size(), Vec3::Zero());
  mNodeOf.assign(P.size(), -1);
  for (std::size_t n = 0; n < mMesh.size(); ++n) mNodeOf[mIndex[n]] = static_cast<std::int32_t>(n);
  mNodeRow.resize(mMesh.size());
  for (std::size_t n = 0; n < mMesh.size(); ++n) mNodeRow[n] = static_cast<std::int32_t>(n / static_cast<std::size_t>(mMesh.perRow));
  for (Index b : mMesh.bonds)
    if (b < 0 || static_cast<std::size_t>(b) >= sim.scene().bonds.size())
      throwValue("membrane", "bond", std::to_string(b), "membrane bond not in the scene");
}

void MembranePressureEffect::applyForces(Simulation& sim) {
  if (mIndex.empty()) return;
  Particles& P = sim.scene().particles;
  Bonds& B = sim.scene().bonds;
  const int R = mMesh.rows, N = mMesh.perRow;
  // diagonal_tension_only (experimental, off by default): the row-to-row bonds carry tension only, no compression and no
  // shear. A bond pushed into compression goes slack: its force, already added by the bond stage, is
  // taken back and its incremental force restarts from zero (its rest length follows the shortening,
  // as a latex membrane wrinkles at ~zero compressive stress); the shear force is taken back always.
  // As full contact bonds (seed), the diagonals' compression and shear springs turn the axial
  // shortening of the sheet during shear into hoop-direction forces that squeeze the specimen
  // (small triaxial test: +78 % of sigma3 at 6 % axial strain, docs/dem-scenarios.md).
  if (mDiagonalTensionOnly)
    for (Index b : mMesh.bonds) {
      if (B.broken[b]) continue;
      const Index i = B.i[b], j = B.j[b];
      if (mNodeRow[mNodeOf[i]] == mNodeRow[mNodeOf[j]]) continue;  // in-row (hoop) bond: full
      const Vec3 nrm(B.nx[b], B.ny[b], B.nz[b]);
      Vec3 F(B.fsx[b], B.fsy[b], B.fsz[b]);  // bond force on j (−F on i) to take back
      B.fsx[b] = B.fsy[b] = B.fsz[b] = 0;
      if (B.fn[b] > 0) {
        F += B.fn[b] * nrm;
        B.fn[b] = 0;
      }
      // the two spheres may not pass through each other: once they overlap (the sheet shortened by
      // more than the initial 0.236 r_m diagonal gap) they repel with the bond stiffness, as the
      // seed's membrane balls contact each other; stored in fn (> 0 compression) so the grain contact
      // force below excludes it like a bond force, and reset at the next step
      const double ov = P.radius[i] + P.radius[j] - (P.position(j) - P.position(i)).norm();
      if (ov > 0) {
        B.fn[b] = B.kn[b] * ov;
        F -= B.fn[b] * nrm;
      }
      P.fx[j] -= F.x(); P.fy[j] -= F.y(); P.fz[j] -= F.z();
      P.fx[i] += F.x(); P.fy[i] += F.y(); P.fz[i] += F.z();
    }
  // in_plane_shear: the radial (out-of-plane) part of each membrane bond's shear force is taken back, in
  // the force and in the bond's carried state. A bonded-sphere sheet otherwise resists any radial offset of
  // two neighbours with ks (a transverse "shear-beam" stiffness a membrane does not have): the sheet is
  // then held off the grains by the laterally fixed edge rows while it sags in under the pressure, and
  // squeezes the specimen once it bulges (docs/dem-scenarios.md). The bonds' normal forces keep their
  // radial components (tension x slope: the membrane's own out-of-plane response).
  if (mInPlaneShear)
    for (Index b : mMesh.bonds) {
      if (B.broken[b]) continue;
      const Index i = B.i[b], j = B.j[b];
      Vec3 er(0.5 * (P.x[i] + P.x[j]) - mMesh.axisPoint.x(), 0.5 * (P.y[i] + P.y[j]) - mMesh.axisPoint.y(), 0);
      const double rn = er.norm();
      if (!(rn > 0)) continue;
      er /= rn;
      const double fr = B.fsx[b] * er.x() + B.fsy[b] * er.y();
      const Vec3 F = fr * er;  // radial part of the shear force on j (−F on i)
      B.fsx[b] -= F.x(); B.fsy[b] -= F.y();
      P.fx[j] -= F.x(); P.fy[j] -= F.y();
      P.fx[i] += F.x(); P.fy[i] += F.y();
    }
  // edge rows: laterally fixed, moving with their platens in z (velocity applied in the next predict)
  // (while edge-radial following is on, e.g. during consolidation, each edge ring is also moved
  // radially, kinematically, to the mean radius of the row next to it)
  const Vec3 ax0 = mMesh.axisPoint;
  const double dt = sim.timestep();
  auto follow = [&](int row, int inner, Index wall) {
    const double vz = wall >= 0 ? sim.scene().walls[wall].velocity.z() : 0.0;
    double vr = 0;
    if (mEdgeFollow && dt > 0) {
      double target = 0, now = 0;
      for (int c = 0; c < N; ++c) {
        const Vec3 a = P.position(mIndex[mMesh.node(inner, c)]), b = P.position(mIndex[mMesh.node(row, c)]);
        target += std::hypot(a.x() - ax0.x(), a.y() - ax0.y());
        now += std::hypot(b.x() - ax0.x(), b.y() - ax0.y());
      }
      vr = (target - now) / N / dt;
    }
    for (int c = 0; c < N; ++c) {
      const Index k = mIndex[mMesh.node(row, c)];
      Vec3 er(P.x[k] - ax0.x(), P.y[k] - ax0.y(), 0);
      er /= std::max(er.norm(), 1e-300);
      P.vx[k] = vr * er.x(); P.vy[k] = vr * er.y(); P.vz[k] = vz;
      P.wx[k] = P.wy[k] = P.wz[k] = 0;
    }
  };
  follow(0, 1, mBottom);
  follow(R - 1, R - 2, mTop);
  // contact force on each node = accumulated force − its bond forces (before the pressure is added)
  for (std::size_t n = 0; n < mMesh.size(); ++n) mContactForce[n] = P.force(mIndex[n]);
  for (Index b : mMesh.bonds) {
    if (B.broken[b]) continue;
    const Vec3 nrm(B.nx[b], B.ny[b], B.nz[b]);
    const Vec3 Fj = B.fn[b] * nrm + Vec3(B.fsx[b], B.fsy[b], B.fsz[b]);
    const std::int32_t ni = mNodeOf[B.i[b]], nj = mNodeOf[B.j[b]];
    if (nj >= 0) mContactForce[nj] -= Fj;
    if (ni >= 0) mContactForce[ni] += Fj;
  }
  const Vec3 ax = mMesh.axisPoint;
  const double rm = mMesh.sphereRadius;
  const double p = mPressure;
  double area = 0, radial = 0, lateral = 0, lateralArea = 0;
  // σ_lat is measured away from the edge rows: the rows next to them pass part of their load to the
  // laterally fixed edge rows through their bonds (an end effect of the seed's constraint)
  const int m0 = R >= 6 ? 2 : 1, m1 = R >= 6 ? R - 3 : R - 2;
  Vec3 net = Vec3::Zero();
  auto pos = [&](int r, int c) { return P.position(mIndex[mMesh.node(r, c)]); };
  for (int r = 1; r + 1 < R; ++r)
    for (int c = 0; c < N; ++c) {
      const Index k = mIndex[mMesh.node(r, c)];
      const Vec3 x = P.position(k);
      const int cl = mMesh.diagLeft(r, c), cr = mMesh.diagRight(r, c);
      const Vec3 A = 0.25 * (pos(r + 1, cr) - pos(r - 1, cl)).cross(pos(r + 1, cl) - pos(r - 1, cr));
      Vec3 rho(x.x() - ax.x(), x.y() - ax.y(), 0);
      const double rr = rho.norm();
      if (!(rr > 0)) continue;
      const Vec3 er = rho / rr;
      const double Am = A.norm();
      double a = Am;
      if (mInner) a *= std::max(0.0, rr - rm) / rr;
      Vec3 e = er;
      if (mDirection == 1 && Am > 0) e = A.dot(er) >= 0 ? Vec3(A / Am) : Vec3(-A / Am);
      const Vec3 F = -p * a * e;
      P.fx[k] += F.x(); P.fy[k] += F.y(); P.fz[k] += F.z();
      area += a;
      radial += -F.dot(er);
      net += F;
      if (r >= m0 && r <= m1) {
        lateral += mContactForce[mMesh.node(r, c)].dot(er);
        lateralArea += a;
      }
    }
  mArea = area;
  mRadialForce = radial;
  mNetForce = net;
  mLateral = lateralArea > 0 ? lateral / lateralArea : 0.0;
  mLateralArea = lateralArea;
}

void MembranePressureEffect::relaxBonds(Simulation& sim) {
  Bonds& B = sim.scene().bonds;
  for (Index b : mMesh.bonds) B.fn[b] = B.fsx[b] = B.fsy[b] = B.fsz[b] = B.mn[b] = B.msx[b] = B.msy[b] = B.msz[b] = 0;
}

// ------------------------------------------------------------------------------- diagnostics

MembraneDiagnostics membraneDiagnostics(const Simulation& sim, const MembranePressureEffect& m) {
  MembraneDiagnostics d;
  const auto& mesh = m.mesh();
  if (!m.ready() || mesh.rows < 3) return d;
  const Scene& S = sim.scene();
  const Particles& P = S.particles;
  const Bonds& B = S.bonds;
  const int R = mesh.rows, N = mesh.perRow;
  const int m0 = R >= 6 ? 2 : 1, m1 = R >= 6 ? R - 3 : R - 2;
  std::unordered_map<Index, int> rowOf;
  rowOf.reserve(mesh.size());
  for (std::size_t n = 0; n < mesh.size(); ++n) rowOf[m.particleIndex(n)] = static_cast<int>(n / static_cast<std::size_t>(N));
  const Vec3 ax = mesh.axisPoint;
  auto radial = [&](Index k) {
    Vec3 e(P.x[k] - ax.x(), P.y[k] - ax.y(), 0);
    const double r = e.norm();
    return r > 0 ? Vec3(e / r) : Vec3::Zero();
  };
  double inRow = 0, diag = 0, shear = 0, hs = 0, ds = 0;
  int nh = 0, nd = 0;
  for (Index b : mesh.bonds) {
    if (B.broken[b]) continue;
    const Index i = B.i[b], j = B.j[b];
    const int ri = rowOf.at(i), rj = rowOf.at(j);
    const Vec3 nrm(B.nx[b], B.ny[b], B.nz[b]);
    const Vec3 Fj = B.fn[b] * nrm + Vec3(B.fsx[b], B.fsy[b], B.fsz[b]);  // force on j; -Fj on i
    const double L = (P.position(j) - P.position(i)).norm();
    const double elong = B.kn[b] > 0 ? -B.fn[b] / B.kn[b] : 0.0;  // incremental from zero: rest at creation
    const double strain = L - elong > 0 ? elong / (L - elong) : 0.0;
    double inward = 0;  // inward radial force the bond puts on the measured nodes
    const Vec3 Fs(B.fsx[b], B.fsy[b], B.fsz[b]);
    if (rj >= m0 && rj <= m1) { inward += -Fj.dot(radial(j)); shear += -Fs.dot(radial(j)); }
    if (ri >= m0 && ri <= m1) { inward += Fj.dot(radial(i)); shear += Fs.dot(radial(i)); }
    if (ri == rj) {
      inRow += inward;
      if (ri >= m0 && ri <= m1) { hs += strain; ++nh; }
    } else {
      diag += inward;
      if (std::min(ri, rj) >= m0 && std::max(ri, rj) <= m1) { ds += strain; ++nd; }
    }
  }
  const double A = m.measuredArea();
  d.pressureStress = m.pressure();
  d.contactStress = m.lateralStress();
  d.inRowBondStress = A > 0 ? inRow / A : 0.0;
  d.diagonalBondStress = A > 0 ? diag / A : 0.0;
  d.shearBondStress = A > 0 ? shear / A : 0.0;
  d.hoopStrain = nh > 0 ? hs / nh : 0.0;
  d.diagonalStrain = nd > 0 ? ds / nd : 0.0;
  double rs = 0, zs0 = 0, zs1 = 0;
  int nr = 0;
  for (int r = m0; r <= m1; ++r)
    for (int c = 0; c < N; ++c) {
      const Vec3 x = P.position(m.particleIndex(mesh.node(r, c)));
      rs += std::hypot(x.x() - ax.x(), x.y() - ax.y());
      ++nr;
    }
  for (int c = 0; c < N; ++c) {
    zs0 += P.position(m.particleIndex(mesh.node(0, c))).z();
    zs1 += P.position(m.particleIndex(mesh.node(R - 1, c))).z();
  }
  d.meanRadius = nr > 0 ? rs / nr : 0.0;
  d.meanRowSpacing = (zs1 - zs0) / N / (R - 1);
  return d;
}

// ------------------------------------------------------------------------------------ volume

std::vector<Vec3> membranePositions(const Scene& scene, const MembranePressureEffect& m) {
  const auto& mesh = m.mesh();
  std::vector<Vec3> x(mesh.size());
  for (std::size_t n = 0; n < mesh.size(); ++n) x[n] = scene.particles.position(m.particleIndex(n));
  return x;
}

double membraneVolume(const Scene& scene, const MembranePressureEffect& m, double zBottom, double zTop) {
  const auto& mesh = m.mesh();
  if (mesh.size() == 0) return 0.0;
  const Vec3 ax = mesh.axisPoint;
  const double rm = mesh.sphereRadius;
  std::vector<double> A(mesh.rows), Z(mesh.rows);
  for (int r = 0; r < mesh.rows; ++r) {
    double a = 0, rs = 0, zs = 0;
    for (int c = 0; c < mesh.perRow; ++c) {
      const Vec3 p = scene.particles.position(m.particleIndex(mesh.node(r, c)));
      const Vec3 q = scene.particles.position(m.particleIndex(mesh.node(r, c + 1)));
      const double px = p.x() - ax.x(), py = p.y() - ax.y(), qx = q.x() - ax.x(), qy = q.y() - ax.y();
      a += 0.5 * (px * qy - qx * py);
      rs += std::hypot(px, py);
      zs += p.z();
    }
    const double rbar = rs / mesh.perRow;
    const double f = rbar > rm ? (rbar - rm) / rbar : 0.0;
    A[r] = std::abs(a) * f * f;
    Z[r] = zs / mesh.perRow;
  }
  double V = A.front() * (Z.front() - zBottom) + A.back() * (zTop - Z.back());
  for (int r = 0; r + 1 < mesh.rows; ++r) V += 0.5 * (A[r] + A[r + 1]) * (Z[r + 1] - Z[r]);
  return V;
}

}  // namespace grainlab::dem
