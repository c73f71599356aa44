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


if particles:
    p = open_data(particles)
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
if contacts:
    c = open_data(contacts)
    c2p = pv.CellDatatoPointData(registrationName='contact_forces', Input=c)
    tube = pv.Tube(registrationName='force_chains', Input=c2p)
    tube.Scalars = ['POINTS', force_array]
    tube.VaryRadius = 'By Absolute Scalar'
    d = pv.Show(tube, view)
    pv.ColorBy(d, ('POINTS', force_array))
    d.RescaleTransferFunctionToDataRange(True, False)
if walls:
    w = open_data(walls)
    d = pv.Show(w, view)
    d.Opacity = 0.2
if last_time is not None:
    view.ViewTime = last_time
    pv.GetAnimationScene().AnimationTime = last_time
pv.ResetCamera(view)
# look at the specimen from the side (z up), slightly from above
f = view.CameraFocalPoint
dist = sum((a - b) ** 2 for a, b in zip(view.CameraPosition, f)) ** 0.5
view.CameraPosition = [f[0], f[1] - dist, f[2] + 0.3 * dist]
view.CameraViewUp = [0, 0, 1]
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
