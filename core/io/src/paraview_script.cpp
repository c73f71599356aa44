// pvpython view scripts written beside grainlab outputs (grainlab/io/vtk.h: ParaviewView).
#include <filesystem>
#include <fmt/format.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/io/vtk.h"

namespace grainlab::io {

namespace {
std::string pyString(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\\' || c == '\'') o += '\\';
    if (c == '\n') { o += "\\n"; continue; }
    o += c;
  }
  return o + "'";
}

// The script body: reads the settings block above it. Kept as one raw string so that the file a user
// opens is plain Python without templating left in it.
constexpr const char* kBody = R"PY(
here = os.path.dirname(os.path.abspath(__file__))
shot = sys.argv[sys.argv.index('--screenshot') + 1] if '--screenshot' in sys.argv else None

view = pv.GetActiveViewOrCreate('RenderView')
view.Background = [1, 1, 1]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
try:
    view.OrientationAxesVisibility = 1
except AttributeError:
    pass
last_time = None


def open_data(name):
    global last_time
    src = pv.OpenDataFile(os.path.join(here, name))
    if src is None:
        raise RuntimeError('ParaView cannot open ' + os.path.join(here, name))
    steps = list(getattr(src, 'TimestepValues', []) or [])
    if steps:
        last_time = steps[-1]
    # arrays as at the last step (the first ones may be empty, e.g. before any bond broke)
    src.UpdatePipeline(steps[-1] if steps else 0.0)
    return src


bars = ['Upper Right Corner', 'Lower Right Corner', 'Lower Left Corner']


def place_bar(array):
    """Scalar bars go to the next free corner (the title sits top left)."""
    try:
        b = pv.GetScalarBar(pv.GetColorTransferFunction(array), view)
        b.WindowLocation = bars.pop(0) if bars else 'Any Location'
        b.ScalarBarLength = 0.3
        b.Title = array
        b.ComponentTitle = ''
        b.TitleColor = [0.1, 0.1, 0.1]  # dark text on the white background
        b.LabelColor = [0.1, 0.1, 0.1]
    except Exception:  # older ParaView: default placement
        pass


coloured = []


def colour(display, assoc, array, preset=None, bar=True):
    pv.ColorBy(display, (assoc, array))
    coloured.append((display, array))
    display.RescaleTransferFunctionToDataRange(True, False)
    if preset:
        try:
            pv.GetColorTransferFunction(array).ApplyPreset(preset, True)
        except Exception:  # preset names differ between ParaView versions: keep the default map
            pass
    if bar:
        display.SetScalarBarVisibility(view, True)
        place_bar(array)


focus = []
r_mean = None
if particles:
    p = open_data(particles)
    rr = p.PointData['radius'].GetRange() if 'radius' in p.PointData.keys() else None
    r_mean = 0.5 * (rr[0] + rr[1]) if rr else None
    glyph = pv.Glyph(registrationName='spheres', Input=p, GlyphType='Sphere')
    glyph.ScaleArray = ['POINTS', 'radius']
    glyph.ScaleFactor = 2.0
    glyph.GlyphMode = 'All Points'
    glyph.GlyphType.ThetaResolution = 12
    glyph.GlyphType.PhiResolution = 12
    d = pv.Show(glyph, view)
    if particle_opacity < 1.0:
        d.Opacity = particle_opacity
    if colour_by and colour_by in p.PointData.keys():
        colour(d, 'POINTS', colour_by)
    else:
        d.DiffuseColor = [0.85, 0.75, 0.55]
    focus.append(glyph)
if bonds:
    b = open_data(bonds)
    bt = pv.Tube(registrationName='bonds', Input=b)
    if r_mean:
        bt.Radius = 0.25 * r_mean
    d = pv.Show(bt, view)
    d.ColorArrayName = ['POINTS', '']  # solid colour
    d.DiffuseColor = [0.3, 0.3, 0.3]
    if not focus:
        focus.append(bt)
if contacts:
    c = open_data(contacts)
    c2p = pv.CellDatatoPointData(registrationName='contact_forces', Input=c)
    tube = pv.Tube(registrationName='force_chains', Input=c2p)
    tube.Scalars = ['POINTS', force_array]
    tube.VaryRadius = 'By Scalar'  # Radius .. Radius x RadiusFactor over the force range
    if r_mean:
        tube.Radius = 0.08 * r_mean
        tube.RadiusFactor = 5.0
    d = pv.Show(tube, view)
    colour(d, 'POINTS', force_array, bar=False)
    if not focus:
        focus.append(tube)
if broken:
    k = open_data(broken)
    kt = pv.Tube(registrationName='broken_bonds', Input=k)
    if r_mean:
        kt.Radius = 0.3 * r_mean
    d = pv.Show(kt, view)
    pv.ColorBy(d, ('CELLS', broken_by))
    lut = pv.GetColorTransferFunction(broken_by)
    try:  # categorical colours: tensile red, shear blue
        lut.InterpretValuesAsCategories = 1
        lut.Annotations = ['0', 'tensile', '1', 'shear']
        lut.IndexedColors = [0.85, 0.1, 0.1, 0.1, 0.3, 0.9]
    except Exception:
        pass
    d.SetScalarBarVisibility(view, True)
    place_bar(broken_by)
if surfaces:
    s = open_data(surfaces)
    d = pv.Show(s, view)
    if surface_by and surface_by in s.CellData.keys():
        colour(d, 'CELLS', surface_by, preset='Rainbow Uniform')
    focus.append(s)
if image:
    img = open_data(image)
    arr = image_array or (img.PointData.keys()[0] if img.PointData.keys() else None)
    ib = img.GetDataInformation().GetBounds()
    centre = [0.5 * (ib[0] + ib[1]), 0.5 * (ib[2] + ib[3]), 0.5 * (ib[4] + ib[5])]
    for name, normal in (('slice_z', [0, 0, 1]), ('slice_y', [0, 1, 0]), ('slice_x', [1, 0, 0])):
        sl = pv.Slice(registrationName=name, Input=img)
        sl.SliceType = 'Plane'
        sl.SliceType.Origin = centre
        sl.SliceType.Normal = normal
        d = pv.Show(sl, view)
        if arr:
            colour(d, 'POINTS', arr, preset='Rainbow Uniform' if arr == 'label' else None, bar=(name == 'slice_z'))
        focus.append(sl)
if membrane:
    mb = open_data(membrane)
    d = pv.Show(mb, view)
    d.ColorArrayName = ['POINTS', '']
    d.DiffuseColor = [0.6, 0.6, 0.6]
    d.Opacity = 0.25
if walls:
    # platens and moulds are drawn larger than the specimen: shown faint, and not used for the camera
    w = open_data(walls)
    d = pv.Show(w, view)
    d.Opacity = 0.08
if last_time is not None:
    view.ViewTime = last_time
    pv.GetAnimationScene().AnimationTime = last_time
for d, a in coloured:  # colour ranges of the step shown (flags such as 'fractured' span 0..1)
    try:
        d.RescaleTransferFunctionToDataRange(False, True)
        if a in ('fractured', 'mode'):
            pv.GetColorTransferFunction(a).RescaleTransferFunction(0.0, 1.0)
    except Exception:
        pass
if title:
    t = pv.Text(registrationName='title', Text=title)
    td = pv.Show(t, view)
    td.FontSize = 13
    td.Color = [0.1, 0.1, 0.1]
    try:
        td.WindowLocation = 'Upper Left Corner'
    except Exception:
        pass
if focus:
    lo, hi = [1e300] * 3, [-1e300] * 3
    for f in focus:
        f.UpdatePipeline(last_time if last_time is not None else 0.0)
        b = f.GetDataInformation().GetBounds()
        if b[0] > b[1]:
            continue
        for a in range(3):
            lo[a] = min(lo[a], b[2 * a])
            hi[a] = max(hi[a], b[2 * a + 1])
    if lo[0] <= hi[0]:
        cx, cy, cz = [0.5 * (lo[a] + hi[a]) for a in range(3)]
        size = max(hi[a] - lo[a] for a in range(3)) or 1.0
        view.CameraFocalPoint = [cx, cy, cz]
        if camera == 'iso':
            view.CameraPosition = [cx + 1.6 * size, cy - 2.2 * size, cz + 1.6 * size]
        else:  # from the side (z up), slightly from above
            view.CameraPosition = [cx, cy - 3.0 * size, cz + 1.0 * size]
        view.CameraViewUp = [0, 0, 1]
        view.CameraParallelProjection = 0
    else:
        pv.ResetCamera(view)
else:
    pv.ResetCamera(view)
if shot:
    view.ViewSize = [900, 700]  # fonts and colour bars are sized for this image
    pv.SaveScreenshot(shot, view, ImageResolution=[900, 700])
    print('saved', shot)
else:
    pv.Render(view)
)PY";
}  // namespace

std::string viewScriptPathFor(const std::string& outputPath) {
  std::filesystem::path p(outputPath);
  std::string ext = p.extension().string();
  if (!ext.empty()) ext = "_" + ext.substr(1);
  return (p.parent_path() / (p.stem().string() + ext + "_view.py")).string();
}

void writeParaviewScript(const std::string& path, const ParaviewView& v) {
  const bool iso = !v.image.empty() || (!v.surfaces.empty() && v.particles.empty());
  std::string s = fmt::format(
      "# grainlab view script: `paraview --script={0}` (GUI) or `pvbatch {0} --screenshot out.png` (image)\n"
      "# {1}\n"
      "import os\nimport sys\nfrom paraview import simple as pv\n\n"
      "# what is shown (paths relative to this script; '' = not shown)\n"
      "title = {2}\n"
      "particles, colour_by, particle_opacity = {3}, {4}, {5}\n"
      "contacts, force_array, walls = {6}, {7}, {8}\n"
      "broken, broken_by, bonds = {9}, {10}, {11}\n"
      "surfaces, surface_by = {12}, {13}\n"
      "image, image_array = {14}, {15}\n"
      "membrane = {17}\n"
      "camera = {16}\n",
      std::filesystem::path(path).filename().string(), v.title, pyString(v.title), pyString(v.particles),
      pyString(v.colourBy), v.particleOpacity, pyString(v.contacts), pyString(v.forceArray), pyString(v.walls),
      pyString(v.brokenBonds), pyString(v.brokenColourBy), pyString(v.bonds), pyString(v.surfaces),
      pyString(v.surfaceColourBy), pyString(v.image), pyString(v.imageArray), pyString(iso ? "iso" : "side"), pyString(v.membrane));
  s += kBody;
  writeTextFileAtomic(path, s);
}

}  // namespace grainlab::io
