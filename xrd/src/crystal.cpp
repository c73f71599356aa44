#include <grainlab/xrd/crystal.h>

#include <grainlab/core/error.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace grainlab::xrd {
namespace {
constexpr double kDeg = M_PI / 180.0;
std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}
Mat3 axisAngle(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }
}  // namespace

void Lattice::validate(const std::string& source) const {
  const char* names[] = {"a", "b", "c"};
  const double len[] = {a, b, c};
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(len[i]) || len[i] <= 0)
      throwValue(source, std::string("lattice.") + names[i], num(len[i]), "cell length must be positive and finite",
                 "> 0 angstrom");
  const char* an[] = {"alpha", "beta", "gamma"};
  const double ang[] = {alpha, beta, gamma};
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(ang[i]) || ang[i] <= 0 || ang[i] >= 180)
      throwValue(source, std::string("lattice.") + an[i], num(ang[i]), "cell angle out of range", "0 < angle < 180 deg");
  const double ca = std::cos(alpha * kDeg), cb = std::cos(beta * kDeg), cg = std::cos(gamma * kDeg);
  const double v2 = 1 - ca * ca - cb * cb - cg * cg + 2 * ca * cb * cg;
  if (!(v2 > 1e-12))
    throwValue(source, "lattice.angles", num(alpha) + "," + num(beta) + "," + num(gamma),
               "the three cell angles cannot close a cell (volume <= 0)", "each angle < sum of the other two");
}

double Lattice::volume() const {
  const double ca = std::cos(alpha * kDeg), cb = std::cos(beta * kDeg), cg = std::cos(gamma * kDeg);
  return a * b * c * std::sqrt(std::max(0.0, 1 - ca * ca - cb * cb - cg * cg + 2 * ca * cb * cg));
}

Lattice Lattice::reciprocal() const {
  const double sa = std::sin(alpha * kDeg), sb = std::sin(beta * kDeg), sg = std::sin(gamma * kDeg);
  const double ca = std::cos(alpha * kDeg), cb = std::cos(beta * kDeg), cg = std::cos(gamma * kDeg);
  const double V = volume();
  Lattice r;
  r.a = b * c * sa / V;
  r.b = a * c * sb / V;
  r.c = a * b * sg / V;
  r.alpha = std::acos(std::clamp((cb * cg - ca) / (sb * sg), -1.0, 1.0)) / kDeg;
  r.beta = std::acos(std::clamp((ca * cg - cb) / (sa * sg), -1.0, 1.0)) / kDeg;
  r.gamma = std::acos(std::clamp((ca * cb - cg) / (sa * sb), -1.0, 1.0)) / kDeg;
  return r;
}

Lattice Lattice::parse(const std::string& text, const std::string& field) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t pos = 0;
      double x = std::stod(item, &pos);
      while (pos < item.size() && std::isspace(static_cast<unsigned char>(item[pos]))) ++pos;
      if (pos != item.size()) throw std::invalid_argument("trailing");
      v.push_back(x);
    } catch (const std::exception&) {
      throwValue({}, field, text, "not a number: '" + item + "'", "a,b,c,alpha,beta,gamma (angstrom, degrees)");
    }
  }
  if (v.size() != 6) throwValue({}, field, text, "expected 6 comma-separated numbers", "a,b,c,alpha,beta,gamma");
  Lattice l{v[0], v[1], v[2], v[3], v[4], v[5]};
  l.validate();
  return l;
}

Lattice quartzLattice() { return Lattice{4.916, 4.916, 5.4054, 90, 90, 120}; }

Mat3 bMatrix(const Lattice& l) {
  l.validate();
  const Lattice r = l.reciprocal();
  const double ca = std::cos(l.alpha * kDeg), sa = std::sin(l.alpha * kDeg);
  const double cbs = std::cos(r.beta * kDeg), sbs = std::sin(r.beta * kDeg);
  const double cgs = std::cos(r.gamma * kDeg), sgs = std::sin(r.gamma * kDeg);
  Mat3 B;
  B << r.a, r.b * cgs, r.c * cbs,  //
      0, r.b * sgs, -r.c * sbs * ca,  //
      0, 0, r.c * sbs * sa;
  return B;
}

Lattice latticeFromB(const Mat3& B) {
  // Direct basis columns A = B^-T; metric G = A^T A.
  const Mat3 A = B.inverse().transpose();
  const Mat3 G = A.transpose() * A;
  Lattice l;
  l.a = std::sqrt(G(0, 0));
  l.b = std::sqrt(G(1, 1));
  l.c = std::sqrt(G(2, 2));
  l.alpha = std::acos(std::clamp(G(1, 2) / (l.b * l.c), -1.0, 1.0)) / kDeg;
  l.beta = std::acos(std::clamp(G(0, 2) / (l.a * l.c), -1.0, 1.0)) / kDeg;
  l.gamma = std::acos(std::clamp(G(0, 1) / (l.a * l.b), -1.0, 1.0)) / kDeg;
  return l;
}

Mat3 directBasis(const Lattice& l) { return bMatrix(l).inverse().transpose(); }

double dSpacing(const Lattice& l, const Vec3& hkl) {
  if (hkl.norm() == 0) throwValue({}, "hkl", "0 0 0", "(000) has no d-spacing", "non-zero Miller indices");
  return 1.0 / (bMatrix(l) * hkl).norm();
}

Mat3 realToReciprocalFrame(const Lattice& l) {
  const Mat3 A = directBasis(l);
  const Mat3 B = bMatrix(l);
  const Vec3 x = A.col(0).normalized();
  const Vec3 z = (B * Vec3(0, 0, 1)).normalized();  // c* direction
  Vec3 xo = (x - x.dot(z) * z).normalized();         // a projected normal to c* (exact for hexagonal)
  const Vec3 y = z.cross(xo);
  Mat3 R;
  R.col(0) = xo;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

std::vector<Mat3> generateGroup(const std::vector<Mat3>& generators) {
  std::vector<Mat3> g{Mat3::Identity()};
  auto contains = [&](const Mat3& m) {
    return std::any_of(g.begin(), g.end(), [&](const Mat3& x) { return (x - m).cwiseAbs().maxCoeff() < 1e-9; });
  };
  bool grew = true;
  while (grew) {
    grew = false;
    const std::size_t n = g.size();
    for (std::size_t i = 0; i < n; ++i)
      for (const Mat3& s : generators) {
        Mat3 m = g[i] * s;
        if (!contains(m)) {
          g.push_back(m);
          grew = true;
        }
      }
    if (g.size() > 96) throw Error(ErrorKind::Internal, "generateGroup: generators do not form a point group");
  }
  return g;
}

std::vector<Mat3> properRotations(SpaceGroup group, const Lattice& l) {
  switch (group) {
    case SpaceGroup::P3221: {
      const Vec3 c = Vec3::UnitZ();
      const Vec3 aDir = directBasis(l).col(0);  // 2-fold axis along a (point group 321)
      return generateGroup({axisAngle(c, 2 * M_PI / 3), axisAngle(aDir, M_PI)});
    }
    case SpaceGroup::Fm3m:
    case SpaceGroup::Im3m:
      return generateGroup({axisAngle(Vec3::UnitX(), M_PI / 2), axisAngle(Vec3::UnitY(), M_PI / 2),
                            axisAngle(Vec3::UnitZ(), M_PI / 2)});
    case SpaceGroup::P1:
    default:
      return {Mat3::Identity()};
  }
}

std::vector<Mat3> laueGroup(SpaceGroup group, const Lattice& l) {
  std::vector<Mat3> gens = properRotations(group, l);
  gens.push_back(-Mat3::Identity());
  return generateGroup(gens);
}

bool isAllowed(SpaceGroup group, int h, int k, int l) {
  if (h == 0 && k == 0 && l == 0) return false;
  switch (group) {
    case SpaceGroup::P3221:
      if (h == 0 && k == 0) return l % 3 == 0;
      return true;
    case SpaceGroup::Fm3m: {
      const bool e = (h % 2 == 0), f = (k % 2 == 0), g = (l % 2 == 0);
      return (e == f) && (f == g);
    }
    case SpaceGroup::Im3m:
      return ((h + k + l) % 2) == 0;
    case SpaceGroup::P1:
    default:
      return true;
  }
}

std::vector<ReflectionFamily> reflectionFamilies(const Lattice& l, SpaceGroup group, double wavelength,
                                                 double tthMaxDeg) {
  requireInRange(wavelength, 1e-4, 100, "wavelength");
  requireInRange(tthMaxDeg, 1e-6, 179.9, "tth_max");
  const Mat3 B = bMatrix(l);
  const double dsMax = 2 * std::sin(0.5 * tthMaxDeg * kDeg) / wavelength;  // 1/d max
  const Mat3 A = directBasis(l);
  const int hmax = static_cast<int>(std::ceil(dsMax * A.col(0).norm())) + 1;
  const int kmax = static_cast<int>(std::ceil(dsMax * A.col(1).norm())) + 1;
  const int lmax = static_cast<int>(std::ceil(dsMax * A.col(2).norm())) + 1;
  if (static_cast<double>(hmax) * kmax * lmax > 2e7)
    throwValue({}, "tth_max", num(tthMaxDeg), "too many reflections to enumerate", "a smaller 2theta range");
  const std::vector<Mat3> laue = laueGroup(group, l);
  const Mat3 Binv = B.inverse();
  std::vector<ReflectionFamily> out;
  std::vector<char> seen;
  const int nh = 2 * hmax + 1, nk = 2 * kmax + 1, nl = 2 * lmax + 1;
  seen.assign(static_cast<std::size_t>(nh) * nk * nl, 0);
  auto idx = [&](int h, int k, int m) {
    return (static_cast<std::size_t>(h + hmax) * nk + (k + kmax)) * nl + (m + lmax);
  };
  for (int h = -hmax; h <= hmax; ++h)
    for (int k = -kmax; k <= kmax; ++k)
      for (int m = -lmax; m <= lmax; ++m) {
        if (seen[idx(h, k, m)] || !isAllowed(group, h, k, m)) continue;
        const Vec3 hkl(h, k, m);
        const double ds = (B * hkl).norm();
        if (ds > dsMax * (1 + 1e-12)) continue;
        ReflectionFamily fam;
        fam.d = 1 / ds;
        fam.tth = 2 * std::asin(std::min(1.0, 0.5 * ds * wavelength)) / kDeg;
        for (const Mat3& op : laue) {
          const Vec3 e = Binv * (op * (B * hkl));
          const Vec3 r = e.array().round();
          if ((e - r).cwiseAbs().maxCoeff() > 1e-6) continue;  // operator not in lattice basis (cannot happen)
          const int a = static_cast<int>(r[0]), b = static_cast<int>(r[1]), c = static_cast<int>(r[2]);
          if (std::abs(a) > hmax || std::abs(b) > kmax || std::abs(c) > lmax) continue;
          if (seen[idx(a, b, c)]) continue;
          seen[idx(a, b, c)] = 1;
          fam.members.push_back(r);
        }
        fam.hkl = *std::max_element(fam.members.begin(), fam.members.end(), [](const Vec3& x, const Vec3& y) {
          return std::lexicographical_compare(x.data(), x.data() + 3, y.data(), y.data() + 3);
        });
        out.push_back(std::move(fam));
      }
  std::sort(out.begin(), out.end(), [](const ReflectionFamily& x, const ReflectionFamily& y) {
    if (std::abs(x.d - y.d) > 1e-9 * x.d) return x.d > y.d;
    return std::lexicographical_compare(y.hkl.data(), y.hkl.data() + 3, x.hkl.data(), x.hkl.data() + 3);
  });
  return out;
}

int Ring::multiplicity() const {
  int m = 0;
  for (const auto& f : families) m += f.multiplicity();
  return m;
}

std::vector<Ring> ringList(const Lattice& l, SpaceGroup group, double wavelength, double tthMaxDeg) {
  std::vector<Ring> rings;
  for (auto& f : reflectionFamilies(l, group, wavelength, tthMaxDeg)) {
    if (rings.empty() || std::abs(rings.back().d - f.d) > 1e-6 * f.d) {
      Ring r;
      r.d = f.d;
      r.tth = f.tth;
      rings.push_back(r);
    }
    rings.back().families.push_back(std::move(f));
  }
  return rings;
}

}  // namespace grainlab::xrd
