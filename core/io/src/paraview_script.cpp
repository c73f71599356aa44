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
    o += c;
  }
  return o + "'";
}
}  // namespace

void writeParaviewScript(const std::string& path, const ParaviewView& v) {
  std::string s = fmt::format(R"(# grainlab view script: `paraview --script={0}` or `pvbatch {0} --screenshot out.png`
# {1}
import os
import sys
from paraview import simple as pv

here = os.path.dirname(os.path.abspath(__file__))
particles, colour_by = {2}, {3}
contacts, force_array, walls = {4}, {5}, {6}
shot = sys.argv[sys.argv.index('--screenshot') + 1] if '--screenshot' in sys.argv else None

view = pv.GetActiveViewOrCreate('RenderView')
view.Background = [1, 1, 1]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
last_time = None


def open_data(name):
    global last_time
    src = pv.OpenDataFile(os.path.join(here, name))
    src.UpdatePipeline()
    steps = list(getattr(src, 'TimestepValues', []) or [])
    if steps:
        last_time = steps[-1]
    return src


focus = None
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
    if colour_by:
        pv.ColorBy(d, ('POINTS', colour_by))
        d.RescaleTransferFunctionToDataRange(True, False)
        d.SetScalarBarVisibility(view, True)
        try:
            pv.GetScalarBar(pv.GetColorTransferFunction(colour_by), view).WindowLocation = 'Upper Right Corner'
        except Exception:  # older ParaView: default placement
            pass
    focus = glyph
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
    pv.ColorBy(d, ('POINTS', force_array))
    d.RescaleTransferFunctionToDataRange(True, False)
    if focus is None:
        focus = tube
if walls:
    # platens and moulds are drawn larger than the specimen: shown faint, and not used for the camera
    w = open_data(walls)
    d = pv.Show(w, view)
    d.Opacity = 0.08
if last_time is not None:
    view.ViewTime = last_time
    pv.GetAnimationScene().AnimationTime = last_time
if focus is not None:
    focus.UpdatePipeline(last_time if last_time is not None else 0.0)
    b = focus.GetDataInformation().GetBounds()
    cx, cy, cz = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])
    size = max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
    # from the side (z up), slightly from above
    view.CameraFocalPoint = [cx, cy, cz]
    view.CameraPosition = [cx, cy - 3.0 * size, cz + 1.0 * size]
    view.CameraViewUp = [0, 0, 1]
    view.CameraParallelProjection = 0
else:
    pv.ResetCamera(view)
if shot:
    pv.SaveScreenshot(shot, view, ImageResolution=[900, 700])
    print('saved', shot)
else:
    pv.Render(view)
)",
                              std::filesystem::path(path).filename().string(), v.title, pyString(v.particles), pyString(v.colourBy), pyString(v.contacts),
                              pyString(v.forceArray), pyString(v.walls));
  writeTextFileAtomic(path, s);
}

}  // namespace grainlab::io
