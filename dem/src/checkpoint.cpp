// Checkpoint / restart of the DEM engine state (dem/checkpoint.h, docs/checkpoint.md).
#include "grainlab/dem/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fmt/format.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/dem/simulation.h"
#include "grainlab/io/hdf5.h"

namespace fs = std::filesystem;

namespace grainlab::dem {

// ---------------------------------------------------------------------------------------------
// StateBlock

namespace {
void requireKey(const std::string& key) {
  if (key.empty() || key.rfind("__", 0) == 0)
    throw Error(Error::Info{ErrorKind::Internal, {}, "key", key, "checkpoint keys must be non-empty and not start with '__'", {}});
  for (char c : key)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
      throw Error(Error::Info{ErrorKind::Internal, {}, "key", key, "checkpoint state-block keys are letters, digits and '_'", {}});
}
constexpr double kMaxExactInt = 9007199254740992.0;  // 2^53
constexpr const char* kKeysAttr = "__keys";          // attribute listing the attribute keys of a group

std::string joinKeys(const std::map<std::string, std::string>& m) {
  std::string s;
  for (const auto& [k, v] : m) s += (s.empty() ? "" : ",") + k;
  return s;
}
std::vector<std::string> splitKeys(const std::string& all) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a < all.size()) {
    std::size_t b = all.find(',', a);
    if (b == std::string::npos) b = all.size();
    if (b > a) out.push_back(all.substr(a, b - a));
    a = b + 1;
  }
  return out;
}
}  // namespace

void StateBlock::setReals(const std::string& key, std::vector<double> v) {
  requireKey(key);
  mReals[key] = std::move(v);
}
void StateBlock::setInts(const std::string& key, const std::vector<std::int64_t>& v) {
  requireKey(key);
  std::vector<double> d(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (std::abs(static_cast<double>(v[k])) >= kMaxExactInt)
      throw Error(Error::Info{ErrorKind::Internal, {}, key, std::to_string(v[k]), "integer too large for a checkpoint", "|v| < 2^53"});
    d[k] = static_cast<double>(v[k]);
  }
  mReals[key] = std::move(d);
}
void StateBlock::setText(const std::string& key, std::string v) {
  requireKey(key);
  mTexts[key] = std::move(v);
}
void StateBlock::setTable(const std::string& key, Table t) {
  requireKey(key);
  mTables[key] = std::move(t);
}
bool StateBlock::has(const std::string& key) const {
  return mReals.count(key) || mTexts.count(key) || mTables.count(key);
}
const std::vector<double>& StateBlock::reals(const std::string& key) const {
  auto it = mReals.find(key);
  if (it == mReals.end()) throwFormat(source, key, {}, "missing entry in checkpoint state block");
  return it->second;
}
double StateBlock::real(const std::string& key) const {
  const auto& v = reals(key);
  if (v.size() != 1) throwFormat(source, key, fmt::format("{} values", v.size()), "checkpoint entry is not a scalar", "1 value");
  return v[0];
}
std::vector<std::int64_t> StateBlock::ints(const std::string& key) const {
  const auto& v = reals(key);
  std::vector<std::int64_t> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!(std::abs(v[k]) < kMaxExactInt) || v[k] != std::floor(v[k]))
      throwFormat(source, fmt::format("{}[{}]", key, k), fmt::format("{}", v[k]), "not an integer");
    out[k] = static_cast<std::int64_t>(v[k]);
  }
  return out;
}
std::int64_t StateBlock::integer(const std::string& key) const {
  auto v = ints(key);
  if (v.size() != 1) throwFormat(source, key, fmt::format("{} values", v.size()), "checkpoint entry is not a scalar", "1 value");
  return v[0];
}
const std::string& StateBlock::text(const std::string& key) const {
  auto it = mTexts.find(key);
  if (it == mTexts.end()) throwFormat(source, key, {}, "missing text in checkpoint state block");
  return it->second;
}
const Table& StateBlock::table(const std::string& key) const {
  auto it = mTables.find(key);
  if (it == mTables.end()) throwFormat(source, key, {}, "missing table in checkpoint state block");
  return it->second;
}

// ---------------------------------------------------------------------------------------------
// hashing

StateHasher& StateHasher::addBytes(const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = mH;
  for (std::size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ull;
  }
  mH = h;
  return *this;
}
StateHasher& StateHasher::add(double v) { return addBytes(&v, sizeof v); }
StateHasher& StateHasher::add(std::int64_t v) { return addBytes(&v, sizeof v); }
StateHasher& StateHasher::add(const std::string& s) {
  add(static_cast<std::int64_t>(s.size()));
  return addBytes(s.data(), s.size());
}
StateHasher& StateHasher::add(const std::vector<double>& v) {
  add(static_cast<std::int64_t>(v.size()));
  return addBytes(v.data(), v.size() * sizeof(double));
}
std::string StateHasher::hex() const { return fmt::format("{:016x}", mH); }

// ---------------------------------------------------------------------------------------------
// engine state as named arrays
//
// The state is visited array by array (ArraySink): arrays that are doubles already are handed over in
// place, the others (ints, flags, histories of other layouts, wall tables) are converted one at a time
// into a scratch vector. Writing a checkpoint therefore holds at most one converted array besides the
// state itself (docs/performance.md, "memory"), and restoring reads one dataset at a time.

namespace {

/// name ("particles/x"), values, count, shape (empty: 1-D)
using ArraySink = std::function<void(const std::string&, const double*, std::size_t, const std::vector<std::size_t>&)>;

static_assert(sizeof(ContactHistory) == 3 * sizeof(double), "ContactHistory is written as 3 doubles per pair");

/// Effect history slots (rolling_resistance's moment), written only when the simulation keeps them:
/// (pairs, slots) beside "neighbors/history" (pairs, 3). Checkpoints written before session 6 hold
/// "neighbors/history" as (pairs, 6) = fs[3], mr[3] and no slot datasets; both layouts are read.
constexpr const char* kPairSlots = "neighbors/history_slots";
constexpr const char* kWallSlots = "neighbors/wall_history_slots";

/// Converts `n` values produced by f(k) into `tmp` and hands them to the sink (dataOnly false: names only).
template <typename F>
void convert(const ArraySink& sink, std::vector<double>& tmp, const std::string& name, std::size_t n, F&& f,
             const std::vector<std::size_t>& shape = {}) {
  tmp.resize(n);
  for (std::size_t k = 0; k < n; ++k) tmp[k] = f(k);
  sink(name, tmp.data(), n, shape);
  tmp.clear();
  tmp.shrink_to_fit();
}
template <typename T>
void ints(const ArraySink& sink, std::vector<double>& tmp, const std::string& name, const std::vector<T>& a) {
  convert(sink, tmp, name, a.size(), [&](std::size_t k) { return static_cast<double>(a[k]); });
}
void doubles(const ArraySink& sink, const std::string& name, const std::vector<double>& a,
             const std::vector<std::size_t>& shape = {}) {
  sink(name, a.data(), a.size(), shape);
}
void history(const ArraySink& sink, const std::string& name, const std::vector<ContactHistory>& h) {
  // fs[3] per pair: the same bytes as the (pairs, 3) dataset
  sink(name, h.empty() ? nullptr : &h.front().fs[0], 3 * h.size(), {h.size(), 3});
}

void visitScene(const Scene& sc, const ArraySink& sink) {
  std::vector<double> tmp;
  const Particles& P = sc.particles;
  auto pa = [&](const char* n, const std::vector<double>& v) { doubles(sink, std::string("particles/") + n, v); };
  pa("x", P.x); pa("y", P.y); pa("z", P.z);
  pa("vx", P.vx); pa("vy", P.vy); pa("vz", P.vz);
  pa("wx", P.wx); pa("wy", P.wy); pa("wz", P.wz);
  pa("qw", P.qw); pa("qx", P.qx); pa("qy", P.qy); pa("qz", P.qz);
  pa("fx", P.fx); pa("fy", P.fy); pa("fz", P.fz);
  pa("tx", P.tx); pa("ty", P.ty); pa("tz", P.tz);
  pa("radius", P.radius); pa("mass", P.mass); pa("inertia", P.inertia);
  ints(sink, tmp, "particles/agglomerate", P.agglomerate);
  ints(sink, tmp, "particles/id", P.id);
  ints(sink, tmp, "particles/fixed", P.fixed);
  const Bonds& B = sc.bonds;
  auto ba = [&](const char* n, const std::vector<double>& v) { doubles(sink, std::string("bonds/") + n, v); };
  ints(sink, tmp, "bonds/i", B.i);
  ints(sink, tmp, "bonds/j", B.j);
  convert(sink, tmp, "bonds/kind", B.kind.size(), [&](std::size_t b) { return static_cast<double>(static_cast<int>(B.kind[b])); });
  ba("radius", B.radius); ba("kn", B.kn); ba("ks", B.ks); ba("sigma_c", B.sigmaC); ba("tau_c", B.tauC);
  ints(sink, tmp, "bonds/agglomerate", B.agglomerate);
  ints(sink, tmp, "bonds/broken", B.broken);
  ba("fn", B.fn); ba("fsx", B.fsx); ba("fsy", B.fsy); ba("fsz", B.fsz);
  ba("mn", B.mn); ba("msx", B.msx); ba("msy", B.msy); ba("msz", B.msz);
  ba("nx", B.nx); ba("ny", B.ny); ba("nz", B.nz);
  const std::size_t nw = sc.walls.size();
  std::vector<double> geo(17 * nw), mot(4 * nw), servo(6 * nw);
  for (std::size_t w = 0; w < nw; ++w) {
    const Wall& W = sc.walls[w];
    double* g = &geo[17 * w];
    g[0] = static_cast<double>(static_cast<int>(W.kind));
    g[1] = static_cast<double>(static_cast<int>(W.role));
    for (int c = 0; c < 3; ++c) { g[2 + c] = W.point[c]; g[5 + c] = W.normal[c]; g[8 + c] = W.axisU[c]; }
    g[11] = W.radius; g[12] = W.halfU; g[13] = W.halfV; g[14] = W.axialMin; g[15] = W.axialMax; g[16] = W.friction;
    double* m = &mot[4 * w];
    for (int c = 0; c < 3; ++c) m[c] = W.velocity[c];
    m[3] = W.radialVelocity;
    double* sv = &servo[6 * w];
    sv[0] = W.servo.enabled ? 1 : 0; sv[1] = W.servo.targetStress; sv[2] = W.servo.area; sv[3] = W.servo.gain;
    sv[4] = W.servo.alpha; sv[5] = W.servo.maxVelocity;
  }
  std::vector<double> stiff(2 * nw);
  for (std::size_t w = 0; w < nw; ++w) { stiff[2 * w] = sc.walls[w].kn; stiff[2 * w + 1] = sc.walls[w].ks; }
  // walls/geometry columns: kind, role, point xyz, normal xyz, axis_u xyz, radius, half_u, half_v,
  // axial_min, axial_max, friction; walls/motion: velocity xyz, radial_velocity;
  // walls/servo: enabled, target_stress, area, gain, alpha, max_velocity; walls/stiffness: kn, ks
  doubles(sink, "walls/geometry", geo, {nw, 17});
  doubles(sink, "walls/motion", mot, {nw, 4});
  doubles(sink, "walls/servo", servo, {nw, 6});
  doubles(sink, "walls/stiffness", stiff, {nw, 2});
}

struct Array {
  std::string name;              // "particles/x"
  std::vector<double> v;
  std::vector<std::size_t> shape;  // empty: 1-D
};
using Snapshot = std::vector<Array>;

/// Reads one dataset (by name, without the leading '/') as doubles; the caller converts and drops it.
using ArraySource = std::function<std::vector<double>(const std::string&)>;
/// Size of a dataset, and a read straight into caller memory (the pair histories: no second copy).
struct ArrayDirect {
  std::function<std::size_t(const std::string&)> size;
  std::function<void(const std::string&, double*, std::size_t)> into;
};

}  // namespace

/// Friend of Simulation and NeighborList: reads and writes their private state.
struct CheckpointAccess {
  static void visit(const Simulation& sim, const ArraySink& sink) {
    visitScene(sim.mScene, sink);
    std::vector<double> tmp;
    const NeighborList& N = sim.mNeighbors;
    ints(sink, tmp, "neighbors/row", N.mRow);
    ints(sink, tmp, "neighbors/partner", N.mJ);
    history(sink, "neighbors/history", N.mHist);
    const std::size_t S = static_cast<std::size_t>(N.mSlots);
    if (S > 0) doubles(sink, kPairSlots, N.mSlot, {N.mJ.size(), S});
    ints(sink, tmp, "neighbors/wall_row", N.mWallRow);
    ints(sink, tmp, "neighbors/wall_particle", N.mWallP);
    history(sink, "neighbors/wall_history", N.mWallHist);
    if (S > 0) doubles(sink, kWallSlots, N.mWallSlot, {N.mWallP.size(), S});
    doubles(sink, "neighbors/x0", N.mX0);
    doubles(sink, "neighbors/y0", N.mY0);
    doubles(sink, "neighbors/z0", N.mZ0);
    convert(sink, tmp, "neighbors/wall_point0", 3 * N.mWallPoint0.size(),
            [&](std::size_t k) { return N.mWallPoint0[k / 3][static_cast<int>(k % 3)]; }, {N.mWallPoint0.size(), 3});
    doubles(sink, "neighbors/wall_radius0", N.mWallRadius0);
    doubles(sink, "neighbors/meta", {static_cast<double>(N.mBuilds), N.mSkin});
    const std::size_t nw = sim.mWallForces.size();
    std::vector<double> wf(6 * nw);
    for (std::size_t w = 0; w < nw; ++w) {
      const WallForce& f = sim.mWallForces[w];
      double* d = &wf[6 * w];
      d[0] = f.force.x(); d[1] = f.force.y(); d[2] = f.force.z();
      d[3] = f.normalForce; d[4] = static_cast<double>(f.contacts); d[5] = f.stiffnessSum;
    }
    doubles(sink, "engine/wall_forces", wf, {nw, 6});
    // Simulation::setWallActive: 1 = active, 0 = out of the force loop (one value per wall)
    convert(sink, tmp, "engine/wall_active", sim.mScene.walls.size(),
            [&](std::size_t w) { return sim.wallActive(static_cast<Index>(w)) ? 1.0 : 0.0; });
    const std::size_t ne = sim.mBreaks.size();
    std::vector<double> br(12 * ne);
    for (std::size_t k = 0; k < ne; ++k) {
      const BondBreakEvent& e = sim.mBreaks[k];
      double* d = &br[12 * k];
      d[0] = e.time; d[1] = static_cast<double>(e.step); d[2] = static_cast<double>(e.bond);
      d[3] = static_cast<double>(e.i); d[4] = static_cast<double>(e.j); d[5] = static_cast<double>(e.agglomerate);
      d[6] = static_cast<double>(static_cast<int>(e.mode));
      d[7] = e.position.x(); d[8] = e.position.y(); d[9] = e.position.z(); d[10] = e.sigmaMax; d[11] = e.tauMax;
    }
    doubles(sink, "engine/bond_breaks", br, {ne, 12});
    doubles(sink, "engine/scalars",
            {sim.mTime, sim.mDt, sim.mDampingWork, sim.mKineticRef, static_cast<double>(sim.mStep),
             static_cast<double>(sim.mContactCount), static_cast<double>(sim.mPairContacts), sim.mOptions.skin});
    for (std::size_t k = 0; k < sim.mStages.size(); ++k)
      doubles(sink, stageDataset(k, sim.mStages[k]->name()), sim.mStages[k]->saveState());
  }
  /// A copy of the whole state (for compareState: tests and diagnostics, not on the run's path).
  static Snapshot capture(const Simulation& sim) {
    Snapshot s;
    visit(sim, [&](const std::string& name, const double* v, std::size_t n, const std::vector<std::size_t>& shape) {
      s.push_back({name, std::vector<double>(v, v + n), shape});
    });
    return s;
  }
  /// Dataset names in visiting order.
  static std::vector<std::string> names(const Simulation& sim) {
    std::vector<std::string> out;
    visit(sim, [&](const std::string& name, const double*, std::size_t, const std::vector<std::size_t>&) { out.push_back(name); });
    return out;
  }
  /// "stages/<position>_<name>" (name reduced to letters, digits and '_').
  static std::string stageDataset(std::size_t k, const char* name) {
    std::string n = name ? name : "";
    for (char& c : n)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) c = '_';
    return fmt::format("stages/{}_{}", k, n);
  }

  /// Overwrites the state of `sim` with the datasets `read` returns (one dataset in memory at a time).
  static void apply(const ArraySource& read, const ArrayDirect& direct, Simulation& sim, const std::string& file) {
    auto get = [&](const std::string& name, std::size_t n, std::size_t width = 1) {
      std::vector<double> v = read(name);
      if (v.size() != n * width)
        throwFormat(file, "/" + name, fmt::format("{} values", v.size()), "dataset has the wrong size",
                    fmt::format("{} values", n * width));
      return v;
    };
    auto asInt = [&](const std::string& name, double v, double lo, double hi) {
      if (!(v >= lo && v <= hi) || v != std::floor(v))
        throwFormat(file, "/" + name, fmt::format("{}", v), "not a valid integer", fmt::format("in [{}, {}]", lo, hi));
      return v;
    };
    auto toInts = [&]<typename T>(std::vector<T>& dst, const std::string& name, const std::vector<double>& v, double lo, double hi) {
      dst.resize(v.size());
      for (std::size_t k = 0; k < v.size(); ++k) dst[k] = static_cast<T>(asInt(name, v[k], lo, hi));
    };
    auto ints = [&]<typename T>(std::vector<T>& dst, const std::string& name, std::size_t n, double lo, double hi) {
      toInts(dst, name, get(name, n), lo, hi);
    };
    // effect history slots of this simulation, and where rolling_resistance's 3 are (old layout's mr)
    const std::size_t S = static_cast<std::size_t>(sim.mNeighbors.historySlots());
    std::ptrdiff_t rollAt = -1;
    {
      std::size_t off = 0;
      for (const Effect* e : sim.mContactEffects) {
        if (std::string(e->name()) == "rolling_resistance") rollAt = static_cast<std::ptrdiff_t>(off);
        off += static_cast<std::size_t>(e->historySlots());
      }
    }
    // count entries (pairs or wall candidates): "name" is (count, 3) doubles = the bytes of the
    // ContactHistory array (read in place), the slots (count, S) from slotName; or, written before
    // session 6, (count, 6) = fs[3], mr[3] (mr goes to rolling_resistance's slots, if it is on)
    auto hist = [&](std::vector<ContactHistory>& dst, std::vector<double>& slots, const std::string& name,
                    const std::string& slotName, std::size_t count) {
      const std::size_t nv = direct.size(name);
      if (nv == 3 * count) {
        dst.resize(count);
        if (nv) direct.into(name, &dst.front().fs[0], nv);
        if (S > 0) {
          slots = read(slotName);
          if (slots.size() != count * S)
            throwFormat(file, "/" + slotName, fmt::format("{} values", slots.size()),
                        "effect history slots missing or of the wrong size", fmt::format("{} values", count * S));
        } else {
          slots.clear();
        }
      } else if (nv == 6 * count) {
        std::vector<double> v(nv);
        direct.into(name, v.data(), nv);
        dst.resize(count);
        slots.assign(count * S, 0.0);
        for (std::size_t k = 0; k < count; ++k) {
          for (int c = 0; c < 3; ++c) dst[k].fs[c] = v[6 * k + c];
          if (rollAt >= 0)
            for (std::size_t c = 0; c < 3; ++c) slots[k * S + static_cast<std::size_t>(rollAt) + c] = v[6 * k + 3 + c];
        }
      } else {
        throwFormat(file, "/" + name, fmt::format("{} values", nv), "history does not match the list",
                    fmt::format("{} or {} values ({} entries x 3, or x 6 before session 6)", 3 * count, 6 * count, count));
      }
    };

    Scene& sc = sim.mScene;
    Particles& P = sc.particles;
    const std::size_t n = P.size();
    auto pd = [&](std::vector<double>& dst, const char* name) { dst = get(std::string("particles/") + name, n); };
    pd(P.x, "x"); pd(P.y, "y"); pd(P.z, "z");
    pd(P.vx, "vx"); pd(P.vy, "vy"); pd(P.vz, "vz");
    pd(P.wx, "wx"); pd(P.wy, "wy"); pd(P.wz, "wz");
    pd(P.qw, "qw"); pd(P.qx, "qx"); pd(P.qy, "qy"); pd(P.qz, "qz");
    pd(P.fx, "fx"); pd(P.fy, "fy"); pd(P.fz, "fz");
    pd(P.tx, "tx"); pd(P.ty, "ty"); pd(P.tz, "tz");
    pd(P.radius, "radius"); pd(P.mass, "mass"); pd(P.inertia, "inertia");
    ints(P.agglomerate, "particles/agglomerate", n, -2147483648.0, 2147483647.0);
    ints(P.id, "particles/id", n, -kMaxExactInt, kMaxExactInt);
    ints(P.fixed, "particles/fixed", n, 0, 63);

    Bonds& B = sc.bonds;
    const std::size_t nb = B.size();
    const double pmax = static_cast<double>(n) - 1;
    ints(B.i, "bonds/i", nb, 0, pmax);
    ints(B.j, "bonds/j", nb, 0, pmax);
    {
      std::vector<int> k;
      ints(k, "bonds/kind", nb, 0, 1);
      for (std::size_t b = 0; b < nb; ++b) B.kind[b] = static_cast<BondKind>(k[b]);
    }
    auto bd = [&](std::vector<double>& dst, const char* name) { dst = get(std::string("bonds/") + name, nb); };
    bd(B.radius, "radius"); bd(B.kn, "kn"); bd(B.ks, "ks"); bd(B.sigmaC, "sigma_c"); bd(B.tauC, "tau_c");
    ints(B.agglomerate, "bonds/agglomerate", nb, -2147483648.0, 2147483647.0);
    ints(B.broken, "bonds/broken", nb, 0, 1);
    bd(B.fn, "fn"); bd(B.fsx, "fsx"); bd(B.fsy, "fsy"); bd(B.fsz, "fsz");
    bd(B.mn, "mn"); bd(B.msx, "msx"); bd(B.msy, "msy"); bd(B.msz, "msz");
    bd(B.nx, "nx"); bd(B.ny, "ny"); bd(B.nz, "nz");

    const std::size_t nw = sc.walls.size();
    const auto geo = get("walls/geometry", nw, 17);
    const auto mot = get("walls/motion", nw, 4);
    const auto servo = get("walls/servo", nw, 6);
    const auto stiff = get("walls/stiffness", nw, 2);
    for (std::size_t w = 0; w < nw; ++w) {
      Wall& W = sc.walls[w];
      const double* g = &geo[17 * w];
      if (g[0] != static_cast<double>(static_cast<int>(W.kind)) || g[1] != static_cast<double>(static_cast<int>(W.role)))
        throwValue(file, "walls[" + std::to_string(w) + "]", W.name,
                   "the checkpoint's wall kind/role differs from the scene being restored (different inputs?)");
      for (int c = 0; c < 3; ++c) { W.point[c] = g[2 + c]; W.normal[c] = g[5 + c]; W.axisU[c] = g[8 + c]; }
      W.radius = g[11]; W.halfU = g[12]; W.halfV = g[13]; W.axialMin = g[14]; W.axialMax = g[15]; W.friction = g[16];
      const double* m = &mot[4 * w];
      for (int c = 0; c < 3; ++c) W.velocity[c] = m[c];
      W.radialVelocity = m[3];
      const double* sv = &servo[6 * w];
      W.servo.enabled = sv[0] != 0; W.servo.targetStress = sv[1]; W.servo.area = sv[2]; W.servo.gain = sv[3];
      W.servo.alpha = sv[4]; W.servo.maxVelocity = sv[5];
      W.kn = stiff[2 * w]; W.ks = stiff[2 * w + 1];
    }

    NeighborList& N = sim.mNeighbors;
    {
      const std::vector<double> row = read("neighbors/row");
      if (row.size() != n + 1 && !row.empty())
        throwFormat(file, "/neighbors/row", fmt::format("{} values", row.size()), "pair list rows do not match the particles",
                    fmt::format("{} values", n + 1));
      const std::vector<double> partner = read("neighbors/partner");
      toInts(N.mRow, "neighbors/row", row, 0, static_cast<double>(partner.size()));
      toInts(N.mJ, "neighbors/partner", partner, 0, pmax);
    }
    hist(N.mHist, N.mSlot, "neighbors/history", kPairSlots, N.mJ.size());
    if (N.mHist.size() != N.mJ.size() || (!N.mRow.empty() && N.mRow.back() != static_cast<std::int64_t>(N.mJ.size())))
      throwFormat(file, "/neighbors", fmt::format("{} pairs", N.mJ.size()), "inconsistent pair list / history");
    {
      const std::vector<double> wrow = read("neighbors/wall_row");
      const std::vector<double> wp = read("neighbors/wall_particle");
      toInts(N.mWallRow, "neighbors/wall_row", wrow, 0, static_cast<double>(wp.size()));
      toInts(N.mWallP, "neighbors/wall_particle", wp, 0, pmax);
    }
    hist(N.mWallHist, N.mWallSlot, "neighbors/wall_history", kWallSlots, N.mWallP.size());
    if (N.mWallHist.size() != N.mWallP.size() || (!N.mWallRow.empty() && N.mWallRow.size() != nw + 1))
      throwFormat(file, "/neighbors", fmt::format("{} wall candidates", N.mWallP.size()), "inconsistent wall lists");
    N.mX0 = read("neighbors/x0");
    N.mY0 = read("neighbors/y0");
    N.mZ0 = read("neighbors/z0");
    {
      const std::vector<double> wp0 = read("neighbors/wall_point0");
      if (wp0.size() % 3) throwFormat(file, "/neighbors/wall_point0", fmt::format("{} values", wp0.size()), "not a multiple of 3");
      N.mWallPoint0.resize(wp0.size() / 3);
      for (std::size_t w = 0; w < N.mWallPoint0.size(); ++w) N.mWallPoint0[w] = Vec3(wp0[3 * w], wp0[3 * w + 1], wp0[3 * w + 2]);
    }
    N.mWallRadius0 = read("neighbors/wall_radius0");
    {
      const auto meta = get("neighbors/meta", 2);
      N.mBuilds = static_cast<std::size_t>(asInt("neighbors/meta", meta[0], 0, kMaxExactInt));
      N.mSkin = meta[1];
    }
    // the previous-build buffers are scratch for the next build; start them empty
    N.clearScratch();

    {
      const auto wf = get("engine/wall_forces", nw, 6);
      sim.mWallForces.assign(nw, WallForce{});
      for (std::size_t w = 0; w < nw; ++w) {
        const double* d = &wf[6 * w];
        WallForce& f = sim.mWallForces[w];
        f.force = Vec3(d[0], d[1], d[2]);
        f.normalForce = d[3];
        f.contacts = static_cast<Index>(asInt("engine/wall_forces", d[4], 0, kMaxExactInt));
        f.stiffnessSum = d[5];
      }
    }
    {
      // checkpoints written before setWallActive existed have no such dataset: all walls active
      const std::vector<double> act = read("engine/wall_active");
      if (!act.empty() && act.size() != nw)
        throwFormat(file, "/engine/wall_active", fmt::format("{} values", act.size()), "dataset has the wrong size",
                    fmt::format("{} values", nw));
      sim.mWallOff.assign(nw, 0);
      for (std::size_t w = 0; w < act.size(); ++w)
        sim.mWallOff[w] = asInt("engine/wall_active", act[w], 0, 1) == 0 ? 1 : 0;
    }
    {
      const std::vector<double> br = read("engine/bond_breaks");
      if (br.size() % 12) throwFormat(file, "/engine/bond_breaks", fmt::format("{} values", br.size()), "not a multiple of 12");
      const std::size_t ne = br.size() / 12;
      sim.mBreaks.resize(ne);
      for (std::size_t k = 0; k < ne; ++k) {
        const double* d = &br[12 * k];
        BondBreakEvent& e = sim.mBreaks[k];
        e.time = d[0];
        e.step = static_cast<Index>(asInt("engine/bond_breaks", d[1], 0, kMaxExactInt));
        e.bond = static_cast<Index>(asInt("engine/bond_breaks", d[2], 0, static_cast<double>(nb)));
        e.i = static_cast<Index>(asInt("engine/bond_breaks", d[3], 0, pmax));
        e.j = static_cast<Index>(asInt("engine/bond_breaks", d[4], 0, pmax));
        e.agglomerate = static_cast<std::int32_t>(asInt("engine/bond_breaks", d[5], -2147483648.0, 2147483647.0));
        e.mode = static_cast<BreakMode>(static_cast<int>(asInt("engine/bond_breaks", d[6], 0, 1)));
        e.position = Vec3(d[7], d[8], d[9]);
        e.sigmaMax = d[10];
        e.tauMax = d[11];
      }
    }
    const auto sc8 = get("engine/scalars", 8);
    sim.mTime = sc8[0];
    sim.mDt = sc8[1];
    sim.mDampingWork = sc8[2];
    sim.mKineticRef = sc8[3];
    sim.mStep = static_cast<Index>(asInt("engine/scalars", sc8[4], 0, kMaxExactInt));
    sim.mContactCount = static_cast<Index>(asInt("engine/scalars", sc8[5], 0, kMaxExactInt));
    sim.mPairContacts = static_cast<Index>(asInt("engine/scalars", sc8[6], 0, kMaxExactInt));
    sim.mOptions.skin = sc8[7];
    for (std::size_t k = 0; k < sim.mStages.size(); ++k) sim.mStages[k]->restoreState(read(stageDataset(k, sim.mStages[k]->name())));
  }
};

// ---------------------------------------------------------------------------------------------

namespace {
/// Hashes name, count and bytes of every array (the same bytes StateHasher::add(vector) hashes).
ArraySink hashSink(StateHasher& h) {
  return [&h](const std::string& name, const double* v, std::size_t n, const std::vector<std::size_t>&) {
    h.add(name).add(static_cast<std::int64_t>(n));
    if (n) h.addBytes(v, n * sizeof(double));
  };
}
}  // namespace

std::string hashScene(const Scene& scene) {
  StateHasher h;
  visitScene(scene, hashSink(h));
  for (const auto& w : scene.walls) h.add(w.name);
  return h.hex();
}

std::string hashState(const Simulation& sim) {
  StateHasher h;
  CheckpointAccess::visit(sim, hashSink(h));
  return h.hex();
}

std::string compareState(const Simulation& a, const Simulation& b) {
  Snapshot sa = CheckpointAccess::capture(a), sb = CheckpointAccess::capture(b);
  for (std::size_t k = 0; k < sa.size() && k < sb.size(); ++k) {
    const Array& x = sa[k];
    const Array& y = sb[k];
    if (x.v.size() != y.v.size()) return fmt::format("{}: {} vs {} values", x.name, x.v.size(), y.v.size());
    for (std::size_t i = 0; i < x.v.size(); ++i)
      if (std::memcmp(&x.v[i], &y.v[i], sizeof(double)) != 0)
        return fmt::format("{}[{}]: {:.17g} vs {:.17g}", x.name, i, x.v[i], y.v[i]);
  }
  return {};
}

namespace {

/// fsync a file or folder (best effort: durability against power loss, not needed after a process kill).
void syncPath(const std::string& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string blockGroup(const std::string& name) { return "/blocks/" + name; }

/// Added in session 5 (Simulation::setWallActive); older checkpoints lack it (all walls active).
constexpr const char* kOptionalWallActive = "engine/wall_active";

}  // namespace

void writeCheckpoint(const std::string& path, const Simulation& sim, const std::map<std::string, std::string>& inputs,
                     const std::map<std::string, StateBlock>& blocks) {
  if (!sim.initialized()) throw Error(ErrorKind::Internal, "writeCheckpoint: the simulation is not initialized");
  for (const auto& [k, v] : inputs) requireKey(k);
  for (const auto& [k, v] : blocks) requireKey(k);
  // Written as "<path>.new" through H5File (its own temporary + rename), synced, then renamed onto
  // <path>: a complete file is on disk before the old checkpoint is replaced.
  const std::string staged = path + ".new";
  {
    io::H5File f(staged, io::H5File::Mode::Create);
    f.setCompression(0);
    f.writeProvenance();
    f.setAttribute("/", "format", std::string(kCheckpointFormat));
    f.setAttribute("/", "step", static_cast<double>(sim.stepCount()));
    f.setAttribute("/", "time", sim.time());
    f.setAttribute("/", "timestep", sim.timestep());
    f.setAttribute("/", "threads", static_cast<double>(sim.options().threads));
    f.setAttribute("/", "particles", static_cast<double>(sim.scene().particles.size()));
    f.setAttribute("/", "bonds", static_cast<double>(sim.scene().bonds.size()));
    f.setAttribute("/", "walls", static_cast<double>(sim.scene().walls.size()));
    f.setAttribute("/", "contact_law", std::string(sim.contactLaw().name()));
    f.setAttribute("/", "bond_law", std::string(sim.bondLaw().name()));
    std::string names;
    for (const auto& w : sim.scene().walls) names += (names.empty() ? "" : ",") + w.name;
    f.setAttribute("/", "wall_names", names);
    f.createGroup("/inputs");
    f.setAttribute("/inputs", kKeysAttr, joinKeys(inputs));
    for (const auto& [k, v] : inputs) f.setAttribute("/inputs", k, v);
    // array by array, in place where the state is doubles already (no copy of the whole state)
    CheckpointAccess::visit(sim, [&f](const std::string& name, const double* v, std::size_t n,
                                      const std::vector<std::size_t>& shape) { f.writeArray("/" + name, v, n, shape); });
    f.createGroup("/blocks");
    for (const auto& [name, b] : blocks) {
      const std::string g = blockGroup(name);
      f.createGroup(g);
      f.createGroup(g + "/reals");
      for (const auto& [k, v] : b.allReals()) f.writeArray(g + "/reals/" + k, v, {});
      f.createGroup(g + "/texts");
      f.setAttribute(g + "/texts", kKeysAttr, joinKeys(b.allTexts()));
      for (const auto& [k, v] : b.allTexts()) f.setAttribute(g + "/texts", k, v);
      f.createGroup(g + "/tables");
      for (const auto& [k, t] : b.allTables()) f.writeTable(g + "/tables/" + k, t);
    }
    f.commit();
  }
  syncPath(staged, false);
  std::error_code ec;
  fs::rename(staged, path, ec);
  if (ec) throwIo(path, "cannot rename the new checkpoint into place: " + ec.message());
  const fs::path parent = fs::path(path).parent_path();
  syncPath(parent.empty() ? std::string(".") : parent.string(), true);
}

CheckpointInfo readCheckpointInfo(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "no checkpoint to resume from (run without --resume, or check --out)");
  io::H5File f(path, io::H5File::Mode::Read);
  CheckpointInfo info;
  info.path = path;
  if (!f.hasAttribute("/", "format")) throwFormat(path, "format", {}, "not a grainlab checkpoint", kCheckpointFormat);
  info.format = f.stringAttribute("/", "format");
  if (info.format != kCheckpointFormat) throwFormat(path, "format", info.format, "unknown checkpoint format", kCheckpointFormat);
  info.step = static_cast<Index>(f.numberAttribute("/", "step"));
  info.time = f.numberAttribute("/", "time");
  info.timestep = f.numberAttribute("/", "timestep");
  info.threads = static_cast<int>(f.numberAttribute("/", "threads"));
  info.particles = static_cast<std::size_t>(f.numberAttribute("/", "particles"));
  info.bonds = static_cast<std::size_t>(f.numberAttribute("/", "bonds"));
  info.walls = static_cast<std::size_t>(f.numberAttribute("/", "walls"));
  // attribute names are not listable through H5File: the writer lists them in the "__keys" attribute
  if (f.exists("/inputs") && f.hasAttribute("/inputs", kKeysAttr))
    for (const auto& k : splitKeys(f.stringAttribute("/inputs", kKeysAttr))) info.inputs[k] = f.stringAttribute("/inputs", k);
  if (f.exists("/blocks")) info.blocks = f.list("/blocks");
  return info;
}

void requireMatchingInputs(const CheckpointInfo& info, const std::map<std::string, std::string>& inputs) {
  for (const auto& [k, v] : inputs) {
    auto it = info.inputs.find(k);
    if (it == info.inputs.end())
      throwValue(info.path, "inputs." + k, {}, "the checkpoint does not record this input (written by another program?)",
                 "a checkpoint written by the same command");
    if (it->second != v)
      throwValue(info.path, "inputs." + k, it->second,
                 "the checkpoint was written for different inputs (" + k + " hash " + it->second + ", now " + v +
                     "); resume only with the same bundle, model and options, or start afresh without --resume",
                 v);
  }
}

namespace {
std::map<std::string, StateBlock> readBlocks(io::H5File& f, const std::string& path);
}  // namespace

std::map<std::string, StateBlock> restoreCheckpoint(const std::string& path, Simulation& sim) {
  const CheckpointInfo info = readCheckpointInfo(path);
  const Scene& sc = sim.scene();
  auto same = [&](const char* what, std::size_t have, std::size_t want) {
    if (have != want)
      throwValue(path, what, std::to_string(want),
                 fmt::format("the checkpoint holds {} {} but the simulation being restored has {} (different inputs?)", want,
                             what, have),
                 std::to_string(have));
  };
  same("particles", sc.particles.size(), info.particles);
  same("bonds", sc.bonds.size(), info.bonds);
  same("walls", sc.walls.size(), info.walls);
  if (info.threads != sim.options().threads)
    throwValue(path, "threads", std::to_string(info.threads),
               fmt::format("the checkpoint was written with {} threads, this run uses {}: bitwise continuation needs the "
                           "same thread count",
                           info.threads, sim.options().threads),
               std::to_string(sim.options().threads));
  io::H5File f(path, io::H5File::Mode::Read);
  {
    std::string names;
    for (const auto& w : sc.walls) names += (names.empty() ? "" : ",") + w.name;
    const std::string stored = f.hasAttribute("/", "wall_names") ? f.stringAttribute("/", "wall_names") : "";
    if (stored != names) throwValue(path, "wall_names", stored, "the checkpoint's walls differ from the scene's", names);
    const std::string law = f.hasAttribute("/", "contact_law") ? f.stringAttribute("/", "contact_law") : "";
    if (law != sim.contactLaw().name()) throwValue(path, "contact_law", law, "a different contact law", sim.contactLaw().name());
  }
  if (!sim.initialized()) sim.initialize();
  // every dataset the writer produces must be there (names from this simulation); then they are read and
  // applied one at a time
  // optional: wall_active (session 5); the effect slots (session 6; a (pairs, 6) history holds them instead,
  // apply() checks that one of the two is there)
  auto optional = [](const std::string& name) { return name == kOptionalWallActive || name == kPairSlots || name == kWallSlots; };
  for (const auto& name : CheckpointAccess::names(sim))
    if (!f.exists("/" + name) && !optional(name)) throwFormat(path, "/" + name, {}, "missing dataset in checkpoint");
  CheckpointAccess::apply([&f, &optional](const std::string& name) {
                            if (optional(name) && !f.exists("/" + name)) return std::vector<double>{};
                            return f.readArray("/" + name);
                          },
                          ArrayDirect{[&f](const std::string& name) { return f.arraySize("/" + name); },
                                      [&f](const std::string& name, double* v, std::size_t n) { f.readArrayInto("/" + name, v, n); }},
                          sim, path);
  return readBlocks(f, path);
}

std::map<std::string, StateBlock> readCheckpointBlocks(const std::string& path) {
  readCheckpointInfo(path);  // Io / Format errors for a missing or foreign file
  io::H5File f(path, io::H5File::Mode::Read);
  return readBlocks(f, path);
}

namespace {
std::map<std::string, StateBlock> readBlocks(io::H5File& f, const std::string& path) {
  std::map<std::string, StateBlock> blocks;
  if (f.exists("/blocks"))
    for (const auto& name : f.list("/blocks")) {
      StateBlock b;
      const std::string g = blockGroup(name);
      b.source = path + " " + g;
      if (f.exists(g + "/reals"))
        for (const auto& k : f.list(g + "/reals")) b.setReals(k, f.readArray(g + "/reals/" + k));
      if (f.exists(g + "/texts") && f.hasAttribute(g + "/texts", kKeysAttr))
        for (const auto& k : splitKeys(f.stringAttribute(g + "/texts", kKeysAttr)))
          b.setText(k, f.stringAttribute(g + "/texts", k));
      if (f.exists(g + "/tables"))
        for (const auto& k : f.list(g + "/tables")) b.setTable(k, f.readTable(g + "/tables/" + k));
      blocks.emplace(name, std::move(b));
    }
  return blocks;
}
}  // namespace

}  // namespace grainlab::dem
