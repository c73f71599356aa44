// Hexagonal close packing clipped to a grain.
#include "grainlab/packing/hcp.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "grainlab/core/error.h"

namespace grainlab::packing {
namespace {

/// 64 equal-volume sample offsets in the unit ball: 4 shells x 16 Fibonacci directions.
const std::vector<Vec3>& ballSamples() {
  static const std::vector<Vec3> pts = [] {
    std::vector<Vec3> p;
    const int shells = 4, dirs = 16;
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int s = 0; s < shells; ++s) {
      const double rad = std::cbrt((s + 0.5) / shells);
      for (int d = 0; d < dirs; ++d) {
        const double z = 1.0 - 2.0 * (d + 0.5) / dirs;
        const double rho = std::sqrt(1.0 - z * z);
        const double phi = golden * d + s * 0.7;  // rotate shells against each other
        p.emplace_back(rad * rho * std::cos(phi), rad * rho * std::sin(phi), rad * z);
      }
    }
    return p;
  }();
  return pts;
}

void validate(const HcpOptions& o) {
  if (!(o.radius > 0) || !std::isfinite(o.radius)) {
    throwValue({}, "radius", std::to_string(o.radius), "hcp sub-sphere radius must be positive and finite", "> 0 (m)");
  }
  if (!(o.minVolumeFraction > 0 && o.minVolumeFraction <= 1)) {
    throwValue({}, "min_volume_fraction", std::to_string(o.minVolumeFraction), "volume fraction out of range", "(0, 1]");
  }
}

}  // namespace

double defaultHcpRadius(const Shape& grain) {
  const double r = 0.1 * grain.principalSemiAxes.z();
  if (!(r > 0)) throwValue(grain.name, "radius", "0", "cannot derive a default radius from a shape of zero width", "give a radius");
  return r;
}

Mat3 hcpLatticeFrame(const Shape& grain, const HcpOptions& o) {
  if (o.orientation == Orientation::PrincipalAxes) return grain.principalAxes;
  return o.rotation.normalized().toRotationMatrix();
}

Agglomerate packHcp(const Shape& grain, const HcpOptions& o) {
  validate(o);
  if (!grain.sdf || grain.bounds.empty()) throwValue({}, "grain", grain.name, "grain shape has no signed distance or bounds");
  const double r = o.radius;
  const double d = 2.0 * r;
  const Mat3 R = hcpLatticeFrame(grain, o);
  const Vec3 origin = grain.centroid + o.offset;
  // grain bounds in lattice coordinates
  Aabb lb;
  for (int c = 0; c < 8; ++c) {
    Vec3 p((c & 1) ? grain.bounds.max.x() : grain.bounds.min.x(), (c & 2) ? grain.bounds.max.y() : grain.bounds.min.y(),
           (c & 4) ? grain.bounds.max.z() : grain.bounds.min.z());
    lb.expand(R.transpose() * (p - origin));
  }
  lb = lb.padded(d);
  const double dy = d * std::sqrt(3.0) / 2.0;
  const double dz = d * std::sqrt(2.0 / 3.0);
  const long k0 = static_cast<long>(std::floor(lb.min.z() / dz)), k1 = static_cast<long>(std::ceil(lb.max.z() / dz));
  const long j0 = static_cast<long>(std::floor(lb.min.y() / dy)) - 1, j1 = static_cast<long>(std::ceil(lb.max.y() / dy)) + 1;
  const double cells = double(k1 - k0 + 1) * double(j1 - j0 + 1) * (lb.extent().x() / d + 3);
  if (cells > 2e9) {
    throwValue({}, "radius", std::to_string(r), "radius too small for the grain: more than 2e9 lattice sites",
               ">= " + std::to_string(r * std::cbrt(cells / 2e9)) + " m");
  }
  const std::vector<Vec3>& samples = ballSamples();
  std::vector<std::vector<Vec3>> perLayer(static_cast<std::size_t>(k1 - k0 + 1));
  tbb::parallel_for(k0, k1 + 1, [&](long k) {
    std::vector<Vec3>& out = perLayer[static_cast<std::size_t>(k - k0)];
    const bool layerB = (k % 2) != 0;
    const double z = k * dz;
    const double bx = layerB ? d / 2.0 : 0.0, by = layerB ? d / (2.0 * std::sqrt(3.0)) : 0.0;
    for (long j = j0; j <= j1; ++j) {
      const double y = j * dy + by;
      const double xs = j * (d / 2.0) + bx;  // x of site i = 0 in this row
      const long i0 = static_cast<long>(std::floor((lb.min.x() - xs) / d)), i1 = static_cast<long>(std::ceil((lb.max.x() - xs) / d));
      for (long i = i0; i <= i1; ++i) {
        const Vec3 pw = origin + R * Vec3(xs + i * d, y, z);
        const double s = grain.sdf(pw);
        bool keep;
        if (o.keep == KeepRule::CentreInside) {
          keep = s < 0.0;
        } else if (s <= -r) {
          keep = true;
        } else if (s >= r) {
          keep = false;
        } else {
          int in = 0;
          for (const Vec3& q : samples) in += grain.sdf(pw + r * q) < 0.0 ? 1 : 0;
          // the centre counts as half a sample: breaks the tie of a plane through the sample set
          const double frac = (double(in) + (s < 0.0 ? 0.5 : 0.0)) / (double(samples.size()) + 0.5);
          keep = frac >= o.minVolumeFraction;
        }
        if (keep) out.push_back(pw);
      }
    }
  });
  Agglomerate agg;
  agg.kind = PackingKind::Hcp;
  for (auto& layer : perLayer) agg.centers.insert(agg.centers.end(), layer.begin(), layer.end());
  // radius larger than the grain: no site inside, or one sub-sphere alone holds more than the grain
  const bool tooLarge = agg.centers.empty() || 4.0 / 3.0 * std::numbers::pi * r * r * r > grain.volume;
  if (tooLarge) {
    if (!o.singleSphereFallback) {
      throwValue(grain.name, "radius", std::to_string(r),
                 agg.centers.empty() ? "no hcp site of this radius lies inside the grain (radius larger than the grain)"
                                     : "one sub-sphere of this radius is larger than the whole grain",
                 "a radius below about half the grain's smallest width, or singleSphereFallback");
    }
    agg.centers.clear();
    agg.centers.push_back(grain.centroid);
    agg.radii.push_back(std::cbrt(3.0 * grain.volume / (4.0 * std::numbers::pi)));
  } else {
    agg.radii.assign(agg.centers.size(), r);
  }
  agg.bonds = findBonds(agg.centers, agg.radii, {o.bondGapTolerance, o.bondRadiusMultiplier});
  fixConnectivity(agg, o.fix, o.bondRadiusMultiplier);
  if (o.computeFidelity) {
    computeFidelity(agg, grain, o.fidelity);
  } else {
    FidelityOptions f;
    f.surfaceDistances = false;
    computeFidelity(agg, grain, f);
  }
  return agg;
}

Agglomerate packHcp(const Mask& grain, const HcpOptions& o) {
  validate(o);
  return packHcp(maskShape(grain), o);
}

Agglomerate packHcp(const LabelVolume& labels, std::int32_t id, const HcpOptions& o) {
  validate(o);
  Agglomerate a = packHcp(labelShape(labels, id), o);
  a.grainId = id;
  return a;
}

}  // namespace grainlab::packing
