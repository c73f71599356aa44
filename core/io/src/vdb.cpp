// OpenVDB: dense <-> sparse grid conversion and .vdb files (FloatGrid, Int32Grid).
#include "grainlab/io/vdb.h"

#include <openvdb/io/File.h>
#include <openvdb/tools/Dense.h>

#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <mutex>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/provenance.h"
#include "io_detail.h"

namespace grainlab::io {
namespace fs = std::filesystem;

void initOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

namespace {

openvdb::math::Transform::Ptr transformFor(const Vec3& h, const Vec3& origin) {
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  m.setToScale(openvdb::Vec3d(h.x(), h.y(), h.z()));
  m.setTranslation(openvdb::Vec3d(origin.x(), origin.y(), origin.z()));
  return openvdb::math::Transform::createLinearTransform(m);
}

double lengthUnitOf(const openvdb::GridBase& g, double requested) {
  if (requested > 0) return requested;
  auto u = g.getMetadata<openvdb::DoubleMetadata>("grainlab_length_unit");
  if (u && u->value() > 0 && std::isfinite(u->value())) return u->value();
  return 1.0;
}

/// Checks the transform is linear and axis aligned; returns voxel size in world units.
Vec3 checkedVoxelSize(const openvdb::GridBase& g, const std::string& file) {
  const auto& xf = g.transform();
  std::string name = g.getName().empty() ? std::string("grid") : g.getName();
  if (!xf.isLinear()) throwFormat(file, name, xf.mapType(), "non-linear grid transform (frustum) is not supported", "a scale + translation");
  openvdb::math::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (r != c && std::abs(m(r, c)) > 1e-12 * std::abs(m(r, r)))
        throwFormat(file, name, xf.mapType(), "rotated grid transform is not supported", "axis-aligned voxels");
  openvdb::Vec3d h = g.voxelSize();
  for (int a = 0; a < 3; ++a)
    if (!(h[a] > 0) || !std::isfinite(h[a]) || m(a, a) < 0)
      throwFormat(file, name, fmt::format("{}", h[a]), "invalid voxel size in grid transform", "> 0");
  return Vec3(h[0], h[1], h[2]);
}

openvdb::CoordBBox denseBox(const openvdb::GridBase& g, const FromGridOptions& o) {
  if (!o.box.empty()) return o.box;
  auto dims = g.getMetadata<openvdb::Vec3IMetadata>("grainlab_dims");
  auto lo = g.getMetadata<openvdb::Vec3IMetadata>("grainlab_index_min");
  if (dims && lo) {
    openvdb::Coord a(lo->value()), d(dims->value());
    return openvdb::CoordBBox(a, a + d - openvdb::Coord(1));
  }
  return g.evalActiveVoxelBoundingBox();
}

template <typename GridT, typename T>
Volume<T> toDense(const GridT& grid, const FromGridOptions& o, const std::string& file) {
  const double unit = lengthUnitOf(grid, o.lengthUnit);
  Vec3 h = checkedVoxelSize(grid, file) * unit;
  openvdb::CoordBBox box = denseBox(grid, o);
  if (box.empty())
    throwFormat(file, grid.getName(), "no active voxels", "grid is empty and has no grainlab_dims metadata",
                "a grid with active voxels");
  openvdb::Coord d = box.dim();
  detail::checkDims(file, d.x(), d.y(), d.z(), sizeof(T), o.maxBytes);
  openvdb::Vec3d w = grid.transform().indexToWorld(box.min());
  Volume<T> v(d.x(), d.y(), d.z(), 1.0, Vec3(w[0], w[1], w[2]) * unit, T{}, o.maxBytes);
  v.setVoxelSize(h);
  openvdb::tools::Dense<T, openvdb::tools::LayoutXYZ> dense(box, v.data());
  openvdb::tools::copyToDense(grid, dense);
  return v;
}

template <typename GridT, typename T>
typename GridT::Ptr fromDense(const Volume<T>& v, T background, T tolerance, const std::string& name, double unit) {
  initOpenVdb();
  if (!(unit > 0) || !std::isfinite(unit)) throwValue({}, "lengthUnit", fmt::format("{}", unit), "invalid length unit", "> 0 metres");
  auto grid = GridT::create(background);
  grid->setTransform(transformFor(v.voxelSize3() / unit, v.origin() / unit));
  grid->insertMeta("grainlab_length_unit", openvdb::DoubleMetadata(unit));
  grid->setName(name);
  if (!v.empty()) {
    openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(v.nx() - 1, v.ny() - 1, v.nz() - 1));
    openvdb::tools::Dense<T, openvdb::tools::LayoutXYZ> dense(box, const_cast<T*>(v.data()));
    openvdb::tools::copyFromDense(dense, *grid, tolerance);
  }
  grid->insertMeta("grainlab_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(v.nx(), v.ny(), v.nz())));
  grid->insertMeta("grainlab_index_min", openvdb::Vec3IMetadata(openvdb::Vec3i(0, 0, 0)));
  return grid;
}

struct PickedGrid {
  openvdb::GridBase::Ptr meta;  ///< metadata + transform, no tree
  std::string name;
};

PickedGrid pickGrid(openvdb::io::File& f, const std::string& path, const std::string& wanted) {
  openvdb::GridPtrVecPtr grids = f.readAllGridMetadata();
  std::string names;
  for (const auto& g : *grids) {
    names += (names.empty() ? "" : ", ") + g->getName() + " (" + g->valueType() + ")";
    if (!wanted.empty()) {
      if (g->getName() == wanted) return {g, g->getName()};
    } else if (g->isType<openvdb::FloatGrid>() || g->isType<openvdb::Int32Grid>()) {
      return {g, g->getName()};
    }
  }
  if (!wanted.empty()) throwFormat(path, "grid", wanted, "no grid of this name in the VDB file", names.empty() ? "a grid" : names);
  throwFormat(path, "grid", names.empty() ? "(no grids)" : names, "no float or int32 grid in the VDB file",
              "a FloatGrid or Int32Grid");
}

VolumeInfo infoOf(const openvdb::GridBase& g, const std::string& path) {
  VolumeInfo info;
  info.format = "vdb";
  if (g.isType<openvdb::FloatGrid>()) info.type = VoxelType::F32;
  else if (g.isType<openvdb::Int32Grid>()) info.type = VoxelType::I32;
  else throwFormat(path, g.getName(), g.valueType(), "unsupported grid value type", "float or int32");
  const double unit = lengthUnitOf(g, 0);
  info.voxelSize = checkedVoxelSize(g, path) * unit;
  info.voxelSizeKnown = g.getMetadata<openvdb::DoubleMetadata>("grainlab_length_unit") != nullptr;
  openvdb::CoordBBox box;
  auto dims = g.getMetadata<openvdb::Vec3IMetadata>("grainlab_dims");
  auto lo = g.getMetadata<openvdb::Vec3IMetadata>("grainlab_index_min");
  if (dims && lo) {
    openvdb::Coord a(lo->value());
    box = openvdb::CoordBBox(a, a + openvdb::Coord(dims->value()) - openvdb::Coord(1));
  } else {
    auto bmin = g.getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MIN);
    auto bmax = g.getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MAX);
    if (!bmin || !bmax) throwFormat(path, g.getName(), {}, "grid has no bounding-box metadata");
    box = openvdb::CoordBBox(openvdb::Coord(bmin->value()), openvdb::Coord(bmax->value()));
  }
  if (box.empty()) throwFormat(path, g.getName(), "empty", "grid has no active voxels");
  openvdb::Coord d = box.dim();
  info.dims = Vec3i(d.x(), d.y(), d.z());
  openvdb::Vec3d w = g.transform().indexToWorld(box.min());
  info.origin = Vec3(w[0], w[1], w[2]) * unit;
  return info;
}

template <typename Fn>
auto guarded(const std::string& path, Fn&& fn) -> decltype(fn()) {
  initOpenVdb();
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
  try {
    return fn();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(Error::Info{ErrorKind::Resource, path, {}, {}, "out of memory reading VDB grid", {}});
  } catch (const std::exception& e) {
    throwFormat(path, "vdb", {}, std::string("unreadable VDB file: ") + e.what(), "an OpenVDB file");
  }
}

template <typename T>
Volume<T> readGridAs(const std::string& path, const std::string& name, std::uint64_t maxBytes, bool labels) {
  return guarded(path, [&]() -> Volume<T> {
    openvdb::io::File f(path);
    f.open(false);
    PickedGrid pg = pickGrid(f, path, name);
    VolumeInfo info = infoOf(*pg.meta, path);
    if (labels && info.type != VoxelType::I32)
      throwFormat(path, pg.name, pg.meta->valueType(), "a label volume needs an integer grid", "an Int32Grid");
    detail::checkDims(path, info.dims.x(), info.dims.y(), info.dims.z(), sizeof(T), maxBytes);
    auto mem = pg.meta->template getMetadata<openvdb::Int64Metadata>(openvdb::GridBase::META_FILE_MEM_BYTES);
    if (mem && static_cast<std::uint64_t>(mem->value()) > maxBytes)
      throw Error(Error::Info{ErrorKind::Resource, path, pg.name, fmt::format("{} bytes", mem->value()),
                              "sparse grid too large", fmt::format("at most {} bytes (raise --max-memory)", maxBytes)});
    openvdb::GridBase::Ptr g = f.readGrid(pg.name);
    f.close();
    FromGridOptions o;
    o.maxBytes = maxBytes;
    if (auto fg = openvdb::GridBase::grid<openvdb::FloatGrid>(g)) {
      if constexpr (std::is_same_v<T, float>) return fromFloatGrid(*fg, o);
    }
    if (auto ig = openvdb::GridBase::grid<openvdb::Int32Grid>(g)) {
      LabelVolume l = fromInt32Grid(*ig, o);
      if constexpr (std::is_same_v<T, std::int32_t>) {
        return l;
      } else {
        Volume<T> v = l.template like<T>();
        for (std::size_t i = 0; i < l.size(); ++i) v[i] = static_cast<T>(l[i]);
        return v;
      }
    }
    throwFormat(path, pg.name, g->valueType(), "unsupported grid value type", "float or int32");
  });
}

}  // namespace

openvdb::FloatGrid::Ptr toFloatGrid(const Volume<float>& v, const ToGridOptions& o) {
  if (!(o.tolerance >= 0)) throwValue({}, "tolerance", fmt::format("{}", o.tolerance), "negative tolerance", ">= 0");
  return fromDense<openvdb::FloatGrid, float>(v, o.background, o.tolerance, o.name, o.lengthUnit);
}

openvdb::Int32Grid::Ptr toInt32Grid(const LabelVolume& v, const ToGridOptions& o) {
  return fromDense<openvdb::Int32Grid, std::int32_t>(v, static_cast<std::int32_t>(o.background), 0, o.name.empty() ? "labels" : o.name, o.lengthUnit);
}

Volume<float> fromFloatGrid(const openvdb::FloatGrid& grid, const FromGridOptions& o) {
  initOpenVdb();
  return toDense<openvdb::FloatGrid, float>(grid, o, grid.getName());
}

LabelVolume fromInt32Grid(const openvdb::Int32Grid& grid, const FromGridOptions& o) {
  initOpenVdb();
  return toDense<openvdb::Int32Grid, std::int32_t>(grid, o, grid.getName());
}

void writeVdbFile(const std::string& path, const openvdb::GridPtrVec& grids) {
  initOpenVdb();
  AtomicOutput out(path);
  try {
    openvdb::io::File f(out.tempPath());
    openvdb::MetaMap meta;
    meta.insertMeta("grainlab_version", openvdb::StringMetadata(version()));
    meta.insertMeta("grainlab_provenance", openvdb::StringMetadata(Provenance::current().toJsonString()));
    f.write(grids, meta);
    f.close();
  } catch (const std::exception& e) {
    throwIo(path, std::string("cannot write VDB file: ") + e.what());
  }
  out.commit();
}

namespace detail {

VolumeInfo probeVdb(const std::string& path, const std::string& gridName) {
  return guarded(path, [&] {
    openvdb::io::File f(path);
    f.open(false);
    PickedGrid pg = pickGrid(f, path, gridName);
    VolumeInfo info = infoOf(*pg.meta, path);
    f.close();
    return info;
  });
}

Volume<float> readVdbF(const std::string& path, const std::string& gridName, std::uint64_t maxBytes) {
  return readGridAs<float>(path, gridName, maxBytes, false);
}

LabelVolume readVdbLabels(const std::string& path, const std::string& gridName, std::uint64_t maxBytes) {
  return readGridAs<std::int32_t>(path, gridName, maxBytes, true);
}

void writeVdb(const std::string& path, const Volume<float>& v) {
  ToGridOptions o;
  o.name = "volume";
  writeVdbFile(path, openvdb::GridPtrVec{toFloatGrid(v, o)});
}

void writeVdb(const std::string& path, const LabelVolume& v) {
  ToGridOptions o;
  o.name = "labels";
  writeVdbFile(path, openvdb::GridPtrVec{toInt32Grid(v, o)});
}

}  // namespace detail
}  // namespace grainlab::io
