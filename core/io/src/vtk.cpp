// VTK XML writers (appended raw binary, zlib compressed) and summary readers; .pvd collections.
#include "grainlab/io/vtk.h"

#include "grainlab/core/report.h"

#include <vtkAppendPolyData.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDiscreteFlyingEdges3D.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <cstdlib>
#include <map>
#include <mutex>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/provenance.h"

namespace grainlab::io {
namespace fs = std::filesystem;

namespace {

class ErrorObserver : public vtkCommand {
 public:
  static ErrorObserver* New() { return new ErrorObserver; }
  void Execute(vtkObject*, unsigned long event, void* data) override {
    if (event == vtkCommand::ErrorEvent) {
      if (!mError && data) mMessage = static_cast<const char*>(data);
      mError = true;
    }
  }
  bool mError = false;
  std::string mMessage;
};

/// VTK reports problems through its global output window (stderr). grainlab turns every VTK failure into
/// a grainlab::Error (observers + return codes), so the window is replaced by a silent one unless
/// GRAINLAB_VTK_VERBOSE is set in the environment.
class QuietOutputWindow : public vtkOutputWindow {
 public:
  static QuietOutputWindow* New() { return new QuietOutputWindow; }
  void DisplayText(const char*) override {}
  void DisplayErrorText(const char*) override {}
  void DisplayWarningText(const char*) override {}
  void DisplayGenericWarningText(const char*) override {}
  void DisplayDebugText(const char*) override {}
};

void quietVtk() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (std::getenv("GRAINLAB_VTK_VERBOSE")) return;
    vtkNew<QuietOutputWindow> w;
    vtkOutputWindow::SetInstance(w);
  });
}

void addString(vtkFieldData* fd, const std::string& name, const std::string& value) {
  vtkNew<vtkStringArray> a;
  a->SetName(name.c_str());
  a->InsertNextValue(value);
  fd->AddArray(a);
}

void addFieldData(vtkDataObject* obj, const FieldData& f, const std::vector<const std::vector<DataArray>*>& arrays) {
  vtkFieldData* fd = obj->GetFieldData();
  for (const auto& [k, v] : f.strings) addString(fd, k, v);
  for (const auto& [k, v] : f.numbers) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(k.c_str());
    a->InsertNextValue(v);
    fd->AddArray(a);
  }
  for (const auto* list : arrays)
    for (const auto& a : *list)
      if (!a.unit.empty()) addString(fd, a.name + "_unit", a.unit);
  addString(fd, "grainlab_provenance", Provenance::current().toJsonString());
}

vtkSmartPointer<vtkDataArray> toVtk(const DataArray& a) {
  vtkSmartPointer<vtkDataArray> out;
  if (const auto* d = std::get_if<std::vector<double>>(&a.values)) {
    auto arr = vtkSmartPointer<vtkDoubleArray>::New();
    arr->SetNumberOfValues(static_cast<vtkIdType>(d->size()));
    for (std::size_t i = 0; i < d->size(); ++i) arr->SetValue(static_cast<vtkIdType>(i), (*d)[i]);
    out = arr;
  } else if (const auto* v = std::get_if<std::vector<Vec3>>(&a.values)) {
    auto arr = vtkSmartPointer<vtkDoubleArray>::New();
    arr->SetNumberOfComponents(3);
    arr->SetNumberOfTuples(static_cast<vtkIdType>(v->size()));
    for (std::size_t i = 0; i < v->size(); ++i) arr->SetTuple3(static_cast<vtkIdType>(i), (*v)[i].x(), (*v)[i].y(), (*v)[i].z());
    out = arr;
  } else {
    const auto& iv = std::get<std::vector<int>>(a.values);
    auto arr = vtkSmartPointer<vtkIntArray>::New();
    arr->SetNumberOfValues(static_cast<vtkIdType>(iv.size()));
    for (std::size_t i = 0; i < iv.size(); ++i) arr->SetValue(static_cast<vtkIdType>(i), iv[i]);
    out = arr;
  }
  out->SetName(a.name.c_str());
  return out;
}

void addArrays(vtkDataSetAttributes* attrs, const std::vector<DataArray>& arrays, std::size_t expected,
               const std::string& path, const char* what) {
  for (const auto& a : arrays) {
    if (a.name.empty()) throw Error(Error::Info{ErrorKind::Internal, path, what, {}, "data array without a name", {}});
    if (a.size() != expected)
      throw Error(Error::Info{ErrorKind::Internal, path, a.name, fmt::format("{} values", a.size()),
                              fmt::format("{} array has the wrong length", what), fmt::format("{} values", expected)});
    attrs->AddArray(toVtk(a));
  }
}

vtkSmartPointer<vtkPoints> toPoints(const std::vector<Vec3>& p, const std::string& path) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(static_cast<vtkIdType>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p[i].allFinite())
      throwValue(path, fmt::format("point {}", i), fmt::format("({}, {}, {})", p[i].x(), p[i].y(), p[i].z()),
                 "non-finite coordinate", "finite positions");
    pts->SetPoint(static_cast<vtkIdType>(i), p[i].x(), p[i].y(), p[i].z());
  }
  return pts;
}

template <typename WriterT>
void writeXml(const std::string& path, vtkDataObject* data) {
  quietVtk();
  AtomicOutput out(path);
  vtkNew<WriterT> w;
  vtkNew<ErrorObserver> obs;
  w->AddObserver(vtkCommand::ErrorEvent, obs);
  w->SetFileName(out.tempPath().c_str());
  w->SetInputData(data);
  w->SetDataModeToAppended();
  w->EncodeAppendedDataOff();
  w->SetCompressorTypeToZLib();
  w->SetCompressionLevel(1);  // fastest zlib level (VTK default: 5)
  w->SetHeaderTypeToUInt64();
  int ok = w->Write();
  if (!ok || obs->mError || w->GetErrorCode() != 0)
    throwIo(path, "VTK writer failed" + (obs->mMessage.empty() ? std::string() : ": " + obs->mMessage));
  out.commit();
}

template <typename T, typename ArrayT>
void writeImage(const std::string& path, const Volume<T>& v, const std::string& name, const FieldData& fd) {
  if (v.empty()) throwValue(path, "dimensions", "0", "cannot write an empty volume", "nx, ny, nz >= 1");
  vtkNew<vtkImageData> img;
  img->SetDimensions(v.nx(), v.ny(), v.nz());
  img->SetSpacing(v.voxelSize3().x(), v.voxelSize3().y(), v.voxelSize3().z());
  img->SetOrigin(v.origin().x(), v.origin().y(), v.origin().z());
  vtkNew<ArrayT> arr;
  arr->SetName(name.c_str());
  // no copy: the writer only reads the voxels while `v` is alive (save = 1: VTK never frees them)
  arr->SetArray(const_cast<T*>(v.data()), static_cast<vtkIdType>(v.size()), 1);
  img->GetPointData()->SetScalars(arr);
  FieldData f = fd;
  f.strings.emplace_back("voxel_size_unit", "m");
  addFieldData(img, f, {});
  writeXml<vtkXMLImageDataWriter>(path, img);
}

}  // namespace

void writeParticlesVtu(const std::string& path, const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<DataArray>& pointArrays, const FieldData& fieldData) {
  if (radii.size() != positions.size())
    throw Error(Error::Info{ErrorKind::Internal, path, "radius", fmt::format("{} values", radii.size()),
                            "radius array has the wrong length", fmt::format("{} values", positions.size())});
  vtkNew<vtkUnstructuredGrid> ug;
  ug->SetPoints(toPoints(positions, path));
  vtkNew<vtkCellArray> cells;
  cells->AllocateExact(static_cast<vtkIdType>(positions.size()), static_cast<vtkIdType>(positions.size()));
  for (std::size_t i = 0; i < positions.size(); ++i) {
    vtkIdType id = static_cast<vtkIdType>(i);
    cells->InsertNextCell(1, &id);
  }
  ug->SetCells(VTK_VERTEX, cells);
  std::vector<DataArray> all;
  all.push_back(DataArray::scalars("radius", radii, "m"));
  for (const auto& a : pointArrays) {
    if (a.name == "radius") throw Error(Error::Info{ErrorKind::Internal, path, "radius", {}, "'radius' is written already", {}});
    all.push_back(a);
  }
  addArrays(ug->GetPointData(), all, positions.size(), path, "point");
  ug->GetPointData()->SetActiveScalars("radius");
  addFieldData(ug, fieldData, {&all});
  writeXml<vtkXMLUnstructuredGridWriter>(path, ug);
}

void writeLinesVtp(const std::string& path, const std::vector<Vec3>& points, const std::vector<std::pair<int, int>>& lines,
                   const std::vector<DataArray>& cellArrays, const std::vector<DataArray>& pointArrays,
                   const FieldData& fieldData) {
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(toPoints(points, path));
  vtkNew<vtkCellArray> cells;
  const int n = static_cast<int>(points.size());
  for (std::size_t k = 0; k < lines.size(); ++k) {
    auto [a, b] = lines[k];
    if (a < 0 || b < 0 || a >= n || b >= n)
      throw Error(Error::Info{ErrorKind::Internal, path, fmt::format("line {}", k), fmt::format("({}, {})", a, b),
                              "point index out of range", fmt::format("indices in [0, {})", n)});
    vtkIdType ids[2] = {a, b};
    cells->InsertNextCell(2, ids);
  }
  pd->SetLines(cells);
  addArrays(pd->GetCellData(), cellArrays, lines.size(), path, "cell");
  addArrays(pd->GetPointData(), pointArrays, points.size(), path, "point");
  addFieldData(pd, fieldData, {&cellArrays, &pointArrays});
  writeXml<vtkXMLPolyDataWriter>(path, pd);
}

void writeTrianglesVtp(const std::string& path, const std::vector<Vec3>& points, const std::vector<std::array<int, 3>>& triangles,
                       const std::vector<DataArray>& cellArrays, const FieldData& fieldData) {
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(toPoints(points, path));
  vtkNew<vtkCellArray> cells;
  const int n = static_cast<int>(points.size());
  for (std::size_t k = 0; k < triangles.size(); ++k) {
    const auto& t = triangles[k];
    for (int c = 0; c < 3; ++c)
      if (t[c] < 0 || t[c] >= n)
        throw Error(Error::Info{ErrorKind::Internal, path, fmt::format("triangle {}", k),
                                fmt::format("({}, {}, {})", t[0], t[1], t[2]), "point index out of range",
                                fmt::format("indices in [0, {})", n)});
    vtkIdType ids[3] = {t[0], t[1], t[2]};
    cells->InsertNextCell(3, ids);
  }
  pd->SetPolys(cells);
  addArrays(pd->GetCellData(), cellArrays, triangles.size(), path, "cell");
  addFieldData(pd, fieldData, {&cellArrays});
  writeXml<vtkXMLPolyDataWriter>(path, pd);
}

void writeImageVti(const std::string& path, const Volume<float>& v, const std::string& arrayName, const FieldData& fd) {
  writeImage<float, vtkFloatArray>(path, v, arrayName, fd);
}
void writeImageVti(const std::string& path, const LabelVolume& v, const std::string& arrayName, const FieldData& fd) {
  writeImage<std::int32_t, vtkIntArray>(path, v, arrayName, fd);
}
void writeImageVti(const std::string& path, const Volume<std::uint8_t>& v, const std::string& arrayName, const FieldData& fd) {
  writeImage<std::uint8_t, vtkUnsignedCharArray>(path, v, arrayName, fd);
}

void writeLabelSurfacesVtp(const std::string& path, const LabelVolume& labels, const FieldData& fieldData) {
  // bounding box of every label, then discrete flying edges on each label's padded sub-volume: the
  // work is the sum of the grain boxes, not (number of labels) x (volume)
  struct Box { Vec3i lo, hi; };
  std::map<std::int32_t, Box> boxes;
  for (int k = 0; k < labels.nz(); ++k)
    for (int j = 0; j < labels.ny(); ++j)
      for (int i = 0; i < labels.nx(); ++i) {
        std::int32_t l = labels(i, j, k);
        if (l <= 0) continue;
        auto [it, fresh] = boxes.try_emplace(l, Box{Vec3i(i, j, k), Vec3i(i, j, k)});
        if (!fresh) {
          it->second.lo = it->second.lo.cwiseMin(Vec3i(i, j, k));
          it->second.hi = it->second.hi.cwiseMax(Vec3i(i, j, k));
        }
      }
  vtkNew<vtkAppendPolyData> append;
  std::vector<vtkSmartPointer<vtkPolyData>> parts;
  const Vec3& h = labels.voxelSize3();
  for (const auto& [label, b] : boxes) {
    Vec3i lo = b.lo - Vec3i::Ones(), dims = b.hi - b.lo + Vec3i::Constant(3);
    vtkNew<vtkImageData> img;
    img->SetDimensions(dims.x(), dims.y(), dims.z());
    img->SetSpacing(h.x(), h.y(), h.z());
    Vec3 o = labels.position(lo.x(), lo.y(), lo.z());
    img->SetOrigin(o.x(), o.y(), o.z());
    vtkNew<vtkUnsignedCharArray> mask;
    mask->SetNumberOfValues(static_cast<vtkIdType>(dims.prod()));
    vtkIdType n = 0;
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          int x = lo.x() + i, y = lo.y() + j, z = lo.z() + k;
          mask->SetValue(n++, labels.inside(x, y, z) && labels(x, y, z) == label ? 1 : 0);
        }
    img->GetPointData()->SetScalars(mask);
    vtkNew<vtkDiscreteFlyingEdges3D> fe;
    fe->SetInputData(img);
    fe->SetValue(0, 1.0);
    fe->ComputeScalarsOff();
    fe->ComputeNormalsOff();
    fe->ComputeGradientsOff();
    fe->Update();
    auto surf = vtkSmartPointer<vtkPolyData>::New();
    surf->ShallowCopy(fe->GetOutput());
    vtkNew<vtkIntArray> id;
    id->SetName("grain_id");
    id->SetNumberOfValues(surf->GetNumberOfCells());
    id->Fill(label);
    surf->GetCellData()->AddArray(id);
    surf->GetPointData()->Initialize();
    parts.push_back(surf);
    append->AddInputData(surf);
  }
  vtkSmartPointer<vtkPolyData> out;
  if (parts.empty()) {
    out = vtkSmartPointer<vtkPolyData>::New();
    out->SetPoints(vtkNew<vtkPoints>());
    vtkNew<vtkIntArray> id;
    id->SetName("grain_id");
    out->GetCellData()->AddArray(id);
  } else {
    append->Update();
    out = append->GetOutput();
  }
  FieldData f = fieldData;
  f.numbers.emplace_back("grain_count", static_cast<double>(boxes.size()));
  addFieldData(out, f, {});
  writeXml<vtkXMLPolyDataWriter>(path, out);
}

PvdWriter::PvdWriter(std::string pvdPath) : mPath(std::move(pvdPath)) {}

void PvdWriter::add(double time, const std::string& datasetPath, int part) {
  requireFinite(time, "time", mPath);
  fs::path base = fs::absolute(fs::path(mPath)).parent_path();
  fs::path rel = fs::absolute(fs::path(datasetPath)).lexically_normal().lexically_relative(base.lexically_normal());
  mEntries.push_back(Entry{time, rel.empty() ? datasetPath : rel.generic_string(), part});
}

void PvdWriter::write() const {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (const auto& e : mEntries)
    s += fmt::format("    <DataSet timestep=\"{:.17g}\" group=\"\" part=\"{}\" file=\"{}\"/>\n", e.time, e.part, htmlEscape(e.file));
  s += "  </Collection>\n</VTKFile>\n";
  writeTextFileAtomic(mPath, s);
}

namespace {
template <typename ReaderT>
VtkSummary summarize(const std::string& path) {
  quietVtk();
  vtkNew<ReaderT> r;
  vtkNew<ErrorObserver> obs;
  r->AddObserver(vtkCommand::ErrorEvent, obs);
  if (!r->CanReadFile(path.c_str())) throwFormat(path, "header", {}, "not a readable VTK XML file of this type");
  r->SetFileName(path.c_str());
  r->Update();
  if (obs->mError || r->GetErrorCode() != 0)
    throwFormat(path, "data", {}, "VTK reader failed" + (obs->mMessage.empty() ? std::string() : ": " + obs->mMessage));
  vtkDataSet* d = r->GetOutput();
  VtkSummary s;
  s.points = static_cast<std::size_t>(d->GetNumberOfPoints());
  s.cells = static_cast<std::size_t>(d->GetNumberOfCells());
  if (s.points > 0) d->GetBounds(s.bounds.data());
  auto ranges = [](vtkDataSetAttributes* attrs, std::vector<std::string>& names,
                   std::vector<std::pair<std::string, std::array<double, 2>>>& out) {
    for (int i = 0; i < attrs->GetNumberOfArrays(); ++i) {
      const char* n = attrs->GetArrayName(i);
      if (!n) continue;
      names.emplace_back(n);
      std::array<double, 2> r{0, 0};
      if (vtkDataArray* a = attrs->GetArray(i); a && a->GetNumberOfTuples() > 0) {
        r = {a->GetRange(0)[0], a->GetRange(0)[1]};
        for (int c = 1; c < a->GetNumberOfComponents(); ++c) {
          r[0] = std::min(r[0], a->GetRange(c)[0]);
          r[1] = std::max(r[1], a->GetRange(c)[1]);
        }
      }
      out.emplace_back(n, r);
    }
  };
  ranges(d->GetPointData(), s.pointArrays, s.pointRanges);
  ranges(d->GetCellData(), s.cellArrays, s.cellRanges);
  for (int i = 0; i < d->GetFieldData()->GetNumberOfArrays(); ++i)
    if (auto* a = d->GetFieldData()->GetAbstractArray(i); a && a->GetName()) s.fieldArrays.emplace_back(a->GetName());
  return s;
}
}  // namespace

VtkSummary readVtkSummary(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
  std::string e = fs::path(path).extension().string();
  if (e == ".vtu") return summarize<vtkXMLUnstructuredGridReader>(path);
  if (e == ".vtp") return summarize<vtkXMLPolyDataReader>(path);
  if (e == ".vti") return summarize<vtkXMLImageDataReader>(path);
  throwFormat(path, "extension", e, "not a VTK XML dataset", ".vtu, .vtp or .vti");
}

std::vector<PvdEntry> readPvd(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
  quietVtk();
  vtkNew<vtkXMLDataParser> p;
  vtkNew<ErrorObserver> obs;
  p->AddObserver(vtkCommand::ErrorEvent, obs);
  p->SetFileName(path.c_str());
  if (!p->Parse() || obs->mError) throwFormat(path, "xml", {}, "malformed .pvd (XML parse error)");
  vtkXMLDataElement* root = p->GetRootElement();
  if (!root || std::string(root->GetName()) != "VTKFile" || !root->GetAttribute("type") ||
      std::string(root->GetAttribute("type")) != "Collection")
    throwFormat(path, "VTKFile", {}, "not a VTK collection", "<VTKFile type=\"Collection\">");
  vtkXMLDataElement* coll = root->FindNestedElementWithName("Collection");
  std::vector<PvdEntry> out;
  if (!coll) return out;
  for (int i = 0; i < coll->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* d = coll->GetNestedElement(i);
    if (std::string(d->GetName()) != "DataSet") continue;
    PvdEntry e;
    double t = 0;
    if (!d->GetScalarAttribute("timestep", t)) throwFormat(path, fmt::format("DataSet {}", i), {}, "missing timestep");
    e.time = t;
    int part = 0;
    d->GetScalarAttribute("part", part);
    e.part = part;
    const char* f = d->GetAttribute("file");
    if (!f) throwFormat(path, fmt::format("DataSet {}", i), {}, "missing file attribute");
    e.file = f;
    out.push_back(e);
  }
  return out;
}

}  // namespace grainlab::io
