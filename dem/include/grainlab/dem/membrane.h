/// @file membrane.h
/// @brief Flexible membrane of bonded spheres for triaxial tests (seed ch. 9, Cil & Alshibli 2014): built
/// into a Scene (addMembrane) or installed into a running Simulation after consolidation (installMembrane).
///
/// Geometry (seed): a cylinder of `rows` × `perRow` membrane spheres of radius r_m whose centres lie
/// at radius R_c = R_specimen + r_m about the specimen axis; row k at height z_k, rows spaced h
/// (seed: h = 2 r_m), odd rows turned by half a spacing (hexagonal layout: six neighbours, two in
/// the row, two above, two below). Each sphere is linked to its six neighbours by force-only contact
/// bonds (BondKind::Contact, kn/ks in N/m, incremental from zero at creation, so the membrane is
/// stress-free as built).
///
/// Confining force (seed Fig. 9.3): the membrane sphere B with diagonal neighbours UL, UR (row
/// above) and LL, LR (row below) receives F_B = −p · a_B · e_B, where the quadrilateral vector area
///   A_B = ¼ (UR − LL) × (UL − LR)
/// is half the area of the quadrilateral UL–UR–LR–LL (= the lattice cell s·h of an undeformed
/// membrane, s the in-row spacing), |A_B| is its magnitude and e_B the outward direction: the
/// horizontal radial unit vector from the specimen axis (seed: "decomposed into x and y components
/// proportional to the position of the sphere"), or the quadrilateral's own normal A_B/|A_B|
/// (`direction = 1`, follows a bulging membrane). With `inner_surface = 1` (default) the area is
/// taken on the surface where grains touch the membrane (radius ρ − r_m instead of the sphere centre
/// radius ρ): a_B = |A_B| (ρ − r_m)/ρ, so the grains see σ3 = p and not p ρ/(ρ − r_m) (3.7 % for the
/// seed's test 1). The area is recomputed from the current positions every step.
///
/// Edge rows (seed): the bottom and top rows are fixed laterally (x, y) and move in z with their
/// platen, at a gap from it (no membrane–platen contact); they carry no pressure force. Interior
/// spheres do not rotate (rotations fixed; the shear springs of the contact bonds then give the
/// sheet out-of-plane shear stiffness).
///
/// Membrane–grain contacts have their own linear law (kn, ks, μ: MembraneContactLaw, which wraps the
/// grain law); membrane–membrane pairs interact only through their bonds. Membrane spheres are
/// recognised by their radius (exactly r_m); grains may not have that radius (Value error).
///
/// Measured quantities (every step, in the effect): lateral stress transmitted to the grains
///   σ_lat = Σ (F_contact · ρ̂) / Σ a_B over the interior rows except the two next to the edge rows
///   (these pass part of their pressure to the laterally fixed edge rows through their bonds),
/// F_contact = the sphere's total force minus its bond forces before the pressure is added; and the
/// volume enclosed by the membrane (inner surface) between the platens (membraneVolume).
///
/// Equivalent sheet stiffness (radial expansion with the axial strain held, small strain; chord
/// lengths s = 2R_c sin(π/N), c = 2R_c sin(π/2N), L² = c² + h²): a node moves out by
///   u = p a R_c² / K,  K = kn s² + 2 (kn c⁴ + ks c² h²)/L²,
/// i.e. a membrane of tensile stiffness E t = K/(s h) (N/m). Choose kn from a latex membrane's E t
/// with this relation.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "grainlab/core/params.h"
#include "grainlab/core/types.h"
#include "grainlab/dem/bonds.h"
#include "grainlab/dem/particles.h"
#include "grainlab/dem/contact_law.h"
#include "grainlab/dem/effect.h"

namespace grainlab::dem {

struct Scene;
class Simulation;

/// How to build a membrane (SI units).
struct MembraneOptions {
  Vec3 axisPoint = Vec3::Zero();   ///< a point on the specimen axis (axis = z); only x, y are used
  double specimenRadius = 0;       ///< R_s (m): sphere centres at R_s + sphereRadius
  double zBottom = 0, zTop = 0;    ///< platen planes (m), zTop > zBottom
  double sphereRadius = 0;         ///< r_m (m), > 0
  double density = 800;            ///< kg/m^3 (seed Table 9.2)
  int perRow = 0;                  ///< spheres per row; 0 => round(2π R_c / (2 r_m)) (touching)
  double rowSpacing = 0;           ///< h (m); 0 => 2 r_m (seed); adjusted so rows fill the height exactly
  double platenGap = 0;            ///< gap between an edge-row sphere and its platen (m); < 0 => 0.1 r_m
  double bondKn = 5e3;             ///< contact-bond normal stiffness (N/m) (seed: 0.5e4)
  double bondKs = 5e3;             ///< contact-bond shear stiffness (N/m)
  double bondStrength = 1e300;     ///< contact-bond normal and shear strength (N)
  std::int64_t firstId = -1;       ///< user id of the first membrane sphere (-1: index at insertion)
};

/// A built membrane: particle user ids row-major (row 0 = bottom edge row), bond indices.
struct MembraneMesh {
  int rows = 0, perRow = 0;
  double sphereRadius = 0;
  double rowSpacing = 0;           ///< h (m) as built
  double platenGap = 0;            ///< m
  Vec3 axisPoint = Vec3::Zero();
  std::vector<std::int64_t> ids;   ///< rows × perRow user ids
  std::vector<Index> bonds;        ///< indices into Scene::bonds

  std::size_t size() const { return ids.size(); }
  /// Node (row, column) with the column taken modulo perRow.
  std::size_t node(int row, int col) const {
    const int c = ((col % perRow) + perRow) % perRow;
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(perRow) + static_cast<std::size_t>(c);
  }
  /// Column of the left/right diagonal neighbour in the row above or below (hexagonal offset).
  int diagLeft(int row, int col) const { return col - 1 + (row & 1); }
  int diagRight(int row, int col) const { return col + (row & 1); }
  /// Triangles of the membrane surface (sphere centres), as node indices (for VTK and volume).
  std::vector<std::array<int, 3>> triangles() const;
};

/// Adds the membrane spheres (fixed flags: edge rows all DOFs, interior rows rotations) and their
/// contact bonds to `scene`. Throws Value error for bad options (naming the field).
MembraneMesh addMembrane(Scene& scene, const MembraneOptions& options);

/// The membrane's spheres (node order, row-major) and bonds as specs for a scene whose next particle
/// index is `firstIndex` (BondSpec::i/j = firstIndex + node). The returned mesh has no bond indices yet.
MembraneMesh membraneSpecs(const MembraneOptions& options, Index firstIndex, std::vector<SphereSpec>& spheres,
                           std::vector<BondSpec>& bonds);

/// Installs a membrane into a running (initialized) simulation, between two steps (seed ch. 9: the membrane
/// replaces the rigid lateral wall of the consolidated specimen): Simulation::addParticles with the spheres
/// and contact bonds of membraneSpecs, so the bonds are stress-free (zero strain) in the installed shape.
/// Returns the mesh with its bond indices. Errors of addParticles (e.g. the time step exceeds the new
/// critical one) leave the simulation unchanged.
MembraneMesh installMembrane(Simulation& sim, const MembraneOptions& options);

/// Membrane–grain contact law: pairs with exactly one sphere of radius r_m use a linear law
/// (kn, ks, Coulomb μ, incremental shear); two overlapping membrane spheres repel with membraneKn
/// (normal only); everything else goes to the wrapped grain law.
class MembraneContactLaw final : public ContactLaw {
 public:
  /// membraneKn: normal stiffness (N/m) repelling two overlapping membrane spheres (0: they pass
  /// through each other; the seed's PFC membrane balls contact each other).
  MembraneContactLaw(std::unique_ptr<ContactLaw> grainLaw, double membraneRadius, double kn, double ks, double mu,
                     double membraneKn = 0.0);
  const char* name() const override { return "membrane_contact"; }
  const ParamSet& params() const override { return mParams; }
  void compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const override;
  double normalStiffness(double ra, double rb, double overlap, const Wall* wall) const override;
  double shearStiffness(double ra, double rb, double overlap, const Wall* wall) const override;
  double strainEnergy(const ContactInput& in, const ContactHistory& h) const override;
  double friction() const override { return mBase->friction(); }
  const ContactLaw& grainLaw() const { return *mBase; }

 private:
  bool isMembrane(double r) const { return r == mRm; }
  std::unique_ptr<ContactLaw> mBase;
  ParamSet mParams;
  double mRm, mKn, mKs, mMu, mKnMM = 0;
};

/// "membrane_pressure" effect: the confining force on the membrane spheres (see the file comment),
/// edge rows following their platens, and the measured lateral stress. Parameters: pressure (Pa;
/// negative = internal pressure, outward), direction (0 seed radial, 1 quadrilateral normal),
/// inner_surface (0/1), diagonal_tension_only (0, default: full contact bonds as the seed; 1,
/// experimental: the row-to-row bonds carry tension only, no compression and no shear, and repel
/// once the two spheres overlap), in_plane_shear (0 default here; runExperiment sets the model's
/// membrane.in_plane_shear, 1 by default: the radial part of every membrane bond's shear force is
/// removed, so the sheet has no out-of-plane shear stiffness). Call attach() before Simulation::initialize
/// (or attach() + setup() after Simulation::addParticles / installMembrane); without a membrane it does nothing.
class MembranePressureEffect final : public Effect {
 public:
  explicit MembranePressureEffect(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "membrane_pressure"; }
  const ParamSet& params() const override { return mParams; }
  void setup(Simulation& sim) override;
  void applyForces(Simulation& sim) override;

  /// The membrane, and the platen walls its edge rows follow in z (-1: edge rows stay put).
  void attach(MembraneMesh mesh, Index bottomPlaten = -1, Index topPlaten = -1);
  const MembraneMesh& mesh() const { return mMesh; }
  /// While on, each edge ring also follows the mean radius of the row next to it (radially, as a
  /// kinematic ring): used during isotropic consolidation, so that the edge rows are fixed where the
  /// membrane settled (the seed installs its membrane on the consolidated specimen). Off by default.
  void setEdgeRowsFollowRadially(bool on) { mEdgeFollow = on; }
  bool edgeRowsFollowRadially() const { return mEdgeFollow; }
  /// Sets every membrane bond force to zero: the membrane becomes stress-free in its current shape (the
  /// seed installs its membrane on the consolidated specimen; runExperiment calls this at the end of
  /// the isotropic consolidation).
  void relaxBonds(Simulation& sim);
  bool diagonalTensionOnly() const { return mDiagonalTensionOnly != 0; }
  bool inPlaneShear() const { return mInPlaneShear != 0; }
  double pressure() const { return mPressure; }
  void setPressure(double p) { mPressure = p; }

  /// Of the last applyForces: lateral stress σ_lat (Pa) transmitted by the grains to the interior
  /// spheres, Σ a_B (m^2), Σ of the pressure forces' radial components (N, inward > 0), and the
  /// vector sum of the pressure forces (N).
  double lateralStress() const { return mLateral; }
  double loadedArea() const { return mArea; }
  /// Σ a_B over the rows σ_lat is measured on (interior rows without the two next to the edge rows).
  double measuredArea() const { return mLateralArea; }
  double radialPressureForce() const { return mRadialForce; }
  Vec3 netPressureForce() const { return mNetForce; }
  /// True after setup found the membrane's spheres (particleIndex, membraneVolume usable).
  bool ready() const { return !mIndex.empty(); }
  /// Engine index of node n (after setup).
  Index particleIndex(std::size_t n) const { return mIndex[n]; }

 private:
  ParamSet mParams;
  double mPressure;
  int mDirection, mInner, mDiagonalTensionOnly, mInPlaneShear = 0;
  std::vector<std::int32_t> mNodeRow;  // node -> row
  MembraneMesh mMesh;
  Index mBottom = -1, mTop = -1;
  bool mEdgeFollow = false;
  std::vector<Index> mIndex;
  std::vector<std::int32_t> mNodeOf;  // engine index -> node (-1: not a membrane sphere)
  std::vector<Vec3> mContactForce;  // scratch
  double mLateral = 0, mArea = 0, mRadialForce = 0, mLateralArea = 0;
  Vec3 mNetForce = Vec3::Zero();
};

/// Volume (m^3) enclosed by the membrane's inner surface (sphere centres moved in by r_m) between the
/// planes z = zBottom and z = zTop: each row is a polygon (area shrunk by ((ρ̄ − r_m)/ρ̄)², ρ̄ its
/// mean radius), integrated over z with the trapezoid rule, the end slices to the platens as
/// prisms of the edge rows.
/// Needs the effect's setup (particle indices) to have run.
double membraneVolume(const Scene& scene, const MembranePressureEffect& membrane, double zBottom, double zTop);

/// Force decomposition of the membrane over the rows σ_lat is measured on (interior rows without the
/// two next to each edge row), each as a stress: Σ (radial force component, inward > 0) / Σ a_B.
/// At static equilibrium contactStress = pressureStress + inRowBondStress + diagonalBondStress: the
/// bonds' share is what makes σ_lat differ from the cell pressure.
struct MembraneDiagnostics {
  double pressureStress = 0;      ///< Pa, the applied pressure forces (= p)
  double contactStress = 0;       ///< Pa, grain contact forces on the nodes, outward > 0 (= σ_lat)
  double inRowBondStress = 0;     ///< Pa, inward radial force of the in-row (hoop) bonds on the nodes
  double diagonalBondStress = 0;  ///< Pa, same for the diagonal bonds (to the rows above and below)
  double shearBondStress = 0;     ///< Pa, the part of inRow + diagonal that comes from the bonds' shear forces
  double hoopStrain = 0;          ///< mean elongation / rest length of the in-row bonds (tension > 0)
  double diagonalStrain = 0;      ///< same for the diagonal bonds
  double meanRadius = 0;          ///< m, mean node distance from the axis over the measured rows
  double meanRowSpacing = 0;      ///< m, mean z distance between neighbouring rows (all rows)
};
/// Diagnostics of the membrane in `sim` (the effect's last applyForces for the pressure and contact
/// parts). Needs the effect's setup to have run.
MembraneDiagnostics membraneDiagnostics(const Simulation& sim, const MembranePressureEffect& membrane);

/// Positions of the membrane nodes (row-major), from the scene (after the effect's setup).
std::vector<Vec3> membranePositions(const Scene& scene, const MembranePressureEffect& membrane);

}  // namespace grainlab::dem
