/// @file contacts.cpp
/// @brief Label contacts: interface faces, normals, coordination (see contacts.h).
#include "grainlab/imaging/contacts.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "grainlab/core/error.h"
#include "grainlab/imaging/filters.h"

namespace grainlab::imaging {

namespace {
struct PairAcc {
  std::int64_t faces = 0;
  Vec3 nsum = Vec3::Zero();
  Vec3 s = Vec3::Zero();
  Mat3 ss = Mat3::Zero();
  Vec3 absn = Vec3::Zero();  // faces per axis
  std::vector<float> grey;
};

}  // namespace

std::vector<Contact> findContacts(const LabelVolume& L, const ContactOptions& o, const Volume<float>* grey) {
  if (grey && grey->dims() != L.dims())
    throwValue({}, "grey", "dims", "grey volume and label volume dimensions differ", "same dimensions");
  const int nx = L.nx(), ny = L.ny(), nz = L.nz();
  std::unordered_map<std::uint64_t, PairAcc> pairs;
  const Vec3 e[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::int32_t a = L(i, j, k);
        if (a <= 0) continue;
        const int nb[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        for (int ax = 0; ax < 3; ++ax) {
          if (nb[ax][ax] >= L.dims()[ax]) continue;
          const std::int32_t b = L(nb[ax][0], nb[ax][1], nb[ax][2]);
          if (b <= 0 || b == a) continue;
          const int lo = std::min(a, b), hi = std::max(a, b);
          PairAcc& P = pairs[(static_cast<std::uint64_t>(lo) << 32) | static_cast<std::uint32_t>(hi)];
          P.faces++;
          P.nsum += (a == lo ? 1.0 : -1.0) * e[ax];  // from lo towards hi
          P.absn[ax] += 1.0;
          Vec3 c = Vec3(i, j, k) + 0.5 * e[ax];
          P.s += c;
          P.ss += c * c.transpose();
          if (grey) P.grey.push_back(0.5f * ((*grey)(i, j, k) + (*grey)(nb[ax][0], nb[ax][1], nb[ax][2])));
        }
      }
  double pore = o.poreLevel, grain = o.grainLevel;
  if (grey) {
    if (std::isnan(pore) || std::isnan(grain)) {
      auto lv = phaseLevels(*grey, L);
      if (std::isnan(pore)) pore = lv.first;
      if (std::isnan(grain)) grain = lv.second;
    }
    if (std::isnan(pore) || std::isnan(grain) || grain == pore) { pore = 0; grain = 1; }
  }
  std::vector<Contact> out;
  for (auto& [key, P] : pairs) {
    if (P.faces < o.minFaces) continue;
    Contact c;
    c.a = static_cast<int>(key >> 32);
    c.b = static_cast<int>(key & 0xffffffffu);
    c.faces = P.faces;
    Vec3 mean = P.s / static_cast<double>(P.faces);
    c.point = L.position(mean.x(), mean.y(), mean.z());
    Vec3 n = P.nsum.norm() > 0 ? Vec3(P.nsum.normalized()) : Vec3(Vec3::UnitZ());
    if (o.normalMethod == ContactOptions::Normal::Faces && P.faces >= o.pcaMinFaces) {
      Mat3 C = P.ss / static_cast<double>(P.faces) - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Mat3> es(C);
      Vec3 pn = es.eigenvectors().col(0);
      // trust PCA only for a clearly flat interface, and when it agrees with the face sum
      bool flat = es.eigenvalues()[0] < 0.5 * es.eigenvalues()[1];
      if (pn.dot(n) < 0) pn = -pn;
      if (flat && pn.dot(n) > std::cos(30.0 * 3.14159265358979323846 / 180.0)) n = pn;
    } else if (o.normalMethod == ContactOptions::Normal::LocalCentroids) {
      // centroids of the two labels' voxels inside a ball around the contact point: for bodies
      // locally symmetric about the contact normal both caps' centroids lie on the normal axis
      const double rho = o.localRadius;
      const int r = static_cast<int>(std::ceil(rho));
      Vec3 sa = Vec3::Zero(), sb = Vec3::Zero();
      double na = 0, nb = 0;
      const int ci = static_cast<int>(std::lround(mean.x())), cj = static_cast<int>(std::lround(mean.y())),
                ck = static_cast<int>(std::lround(mean.z()));
      for (int k = std::max(0, ck - r); k <= std::min(nz - 1, ck + r); ++k)
        for (int j = std::max(0, cj - r); j <= std::min(ny - 1, cj + r); ++j)
          for (int i = std::max(0, ci - r); i <= std::min(nx - 1, ci + r); ++i) {
            const std::int32_t l = L(i, j, k);
            if (l != c.a && l != c.b) continue;
            Vec3 p(i, j, k);
            if ((p - mean).squaredNorm() > rho * rho) continue;
            if (l == c.a) { sa += p; na += 1; } else { sb += p; nb += 1; }
          }
      if (na > 0 && nb > 0) {
        Vec3 d = sb / nb - sa / na;
        if (d.norm() > 1e-9) n = d.normalized();
      }
    }
    c.normal = n;
    const double h2 = L.voxelSize() * L.voxelSize();
    c.area = (P.absn.x() * std::abs(n.x()) + P.absn.y() * std::abs(n.y()) + P.absn.z() * std::abs(n.z())) * h2;
    if (grey) {
      auto& g = P.grey;
      std::size_t m = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(o.coreFraction * g.size())));
      std::nth_element(g.begin(), g.begin() + (m - 1), g.end(), std::greater<float>());
      double s = 0;
      for (std::size_t t = 0; t < m; ++t) s += g[t];
      c.strength = (s / m - pore) / (grain - pore);
      if (c.strength < o.contactLevel) continue;
    }
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const Contact& x, const Contact& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  return out;
}

std::vector<int> coordinationNumbers(const std::vector<Contact>& contacts, int maxId) {
  std::vector<int> z(maxId + 1, 0);
  for (const auto& c : contacts) {
    if (c.a <= maxId) z[c.a]++;
    if (c.b <= maxId) z[c.b]++;
  }
  return z;
}

double setCoordination(std::vector<GrainRecord>& grains, const std::vector<Contact>& contacts, bool excludeBoundary) {
  int maxId = 0;
  for (const auto& g : grains) maxId = std::max(maxId, g.id);
  auto z = coordinationNumbers(contacts, maxId);
  double sum = 0;
  int n = 0;
  for (auto& g : grains) {
    g.coordination = z[g.id];
    if (excludeBoundary && g.touchesBoundary) continue;
    sum += g.coordination;
    ++n;
  }
  return n ? sum / n : 0.0;
}

Table contactTable(const std::vector<Contact>& contacts) {
  Table t({"a", "b", "faces", "area", "x", "y", "z", "nx", "ny", "nz", "strength"});
  for (const auto& c : contacts)
    t.addRow({double(c.a), double(c.b), double(c.faces), c.area, c.point.x(), c.point.y(), c.point.z(), c.normal.x(),
              c.normal.y(), c.normal.z(), c.strength});
  return t;
}

}  // namespace grainlab::imaging
