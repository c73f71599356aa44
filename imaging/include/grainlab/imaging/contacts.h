/// @file contacts.h
/// @brief Contacts between labels: interface area (voxel faces), contact point, contact normal,
/// coordination number per grain and specimen mean.
///
/// Two labels are in contact when they share voxel faces. Contact normal (default): the difference
/// of the centroids of the two labels' voxels inside a small ball around the interface centre
/// (for two bodies locally symmetric about the normal, e.g. any two spheres, both cap centroids lie
/// on the normal axis, so the estimate is unbiased whatever the radii); alternative: the sum of the
/// oriented interface faces (exact for a digitised plane), refined by PCA of the face centres.
///
/// Over-detection after blur: grains with a surface gap of ~1-2 voxels are often bridged by the
/// threshold. With the grey volume supplied, a contact is kept only if the grey level at the
/// interface reaches `contactLevel` (fraction between the pore and grain grey levels): the mean of
/// the `coreFraction` brightest interface faces (each face = mean of its two voxels).
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/core/volume.h"
#include "grainlab/imaging/grain_table.h"

namespace grainlab::imaging {

struct Contact {
  int a = 0, b = 0;               ///< label ids, a < b
  std::int64_t faces = 0;         ///< shared voxel faces (contact area in voxel faces)
  double area = 0.0;              ///< m^2: faces projected on the normal (sum of |n . face normal| h^2)
  Vec3 point = Vec3::Zero();      ///< m: centre of the interface faces
  Vec3 normal = Vec3::UnitZ();    ///< unit, from a towards b
  double strength = 1.0;          ///< interface grey level as fraction pore(0) -> grain(1); 1 without grey
};

struct ContactOptions {
  std::int64_t minFaces = 1;      ///< ignore interfaces with fewer faces
  enum class Normal { Faces, LocalCentroids };
  /// Faces: oriented face sum refined by PCA of the face centres; LocalCentroids (default): the
  /// difference of the centroids of the two labels' voxels within localRadius of the contact point.
  Normal normalMethod = Normal::LocalCentroids;
  double localRadius = 5.0;       ///< voxels (LocalCentroids)
  int pcaMinFaces = 12;           ///< Faces: refine by PCA from this many faces on
  double contactLevel = 0.75;     ///< with grey: keep contacts whose interface strength >= this
  double coreFraction = 0.25;     ///< brightest fraction of interface faces averaged for the strength
  /// Grey levels of pore and grain; NaN = phaseLevels() (interior medians).
  double poreLevel = std::numeric_limits<double>::quiet_NaN();
  double grainLevel = std::numeric_limits<double>::quiet_NaN();
};

/// All contacts (sorted by (a, b)). `grey` (optional, same dims) enables the bridged-gap rejection.
std::vector<Contact> findContacts(const LabelVolume& labels, const ContactOptions& options = {},
                                  const Volume<float>* grey = nullptr);

/// Coordination numbers indexed by label id (size maxId + 1).
std::vector<int> coordinationNumbers(const std::vector<Contact>& contacts, int maxId);
/// Fills GrainRecord::coordination; returns the mean over grains (optionally excluding grains that
/// touch the volume boundary, whose neighbours are partly outside).
double setCoordination(std::vector<GrainRecord>& grains, const std::vector<Contact>& contacts, bool excludeBoundary = true);

/// contacts.csv columns: a, b, faces, area, x, y, z, nx, ny, nz, strength.
Table contactTable(const std::vector<Contact>& contacts);

}  // namespace grainlab::imaging
