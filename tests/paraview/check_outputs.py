"""Opens every VTK output of a grainlab run folder in ParaView's own Python, checks the expected
arrays and time steps, renders each to PNG and checks the image is not blank.

Usage: pvbatch --force-offscreen-rendering check_outputs.py RUN_DIR SPEC.json
SPEC.json: {"files": {"particles.pvd": {"point_arrays": ["radius", ...], "min_timesteps": 2}, ...},
            "scripts": ["view.py", ...]}
Per file: point_arrays, cell_arrays, field_arrays (names), min_timesteps, min_points, min_cells (at the
last time step), point_range / cell_range ({"name": [lo, hi]}), render: surface | glyph | tube | slice |
contour | none.
Exit status 0 when every check passes; prints one line per file.
"""
import json
import os
import sys

from paraview import simple as pv  # noqa: E402


def nonblank(png_path):
    """True if the rendered image has enough non-background pixels (uses VTK's PNG reader)."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkPNGReader()
    r.SetFileName(png_path)
    r.Update()
    img = r.GetOutput()
    arr = vtk_to_numpy(img.GetPointData().GetScalars())
    if arr.ndim == 1:
        arr = arr.reshape(-1, 1)
    rgb = arr[:, :3].astype(int)
    bg = rgb[0]
    differing = (abs(rgb - bg).sum(axis=1) > 30).sum()
    return differing / float(len(rgb)), differing


def reset_session():
    """Deletes every view and pipeline object, so that each view script starts from an empty session."""
    for v in list(pv.GetViews()):
        pv.Delete(v)
    for _ in range(20):
        left = list(pv.GetSources().values())
        if not left:
            break
        for s in left:
            try:
                pv.Delete(s)
            except Exception:  # noqa: BLE001  (still has consumers: deleted in a later pass)
                pass


def main():
    run_dir, spec_path = sys.argv[1], sys.argv[2]
    spec = json.load(open(spec_path))
    failures = 0
    for name, want in spec["files"].items():
        path = os.path.join(run_dir, name)
        if not os.path.exists(path):
            print(f"FAIL {name}: missing")
            failures += 1
            continue
        src = pv.OpenDataFile(path)
        if src is None:
            print(f"FAIL {name}: ParaView has no reader for it")
            failures += 1
            continue
        steps = list(getattr(src, "TimestepValues", []) or [])
        # time series are checked at their last step (early steps may be empty, e.g. no bond broken yet)
        src.UpdatePipeline(steps[-1] if steps else 0.0)
        info = src.GetDataInformation()
        npts = info.GetNumberOfPoints()
        pnames = [src.PointData.GetArray(i).GetName() for i in range(len(src.PointData))]
        cnames = [src.CellData.GetArray(i).GetName() for i in range(len(src.CellData))]
        problems = []
        for a in want.get("point_arrays", []):
            if a not in pnames:
                problems.append(f"point array '{a}' missing (has {pnames})")
        for a in want.get("cell_arrays", []):
            if a not in cnames:
                problems.append(f"cell array '{a}' missing (has {cnames})")
        if len(steps) < want.get("min_timesteps", 0):
            problems.append(f"{len(steps)} time steps < {want['min_timesteps']}")
        if npts < want.get("min_points", 1):
            problems.append(f"{npts} points")
        fnames = [src.FieldData.GetArray(i).GetName() for i in range(len(src.FieldData))]
        for a in want.get("field_arrays", []):
            if a not in fnames:
                problems.append(f"field array '{a}' missing (has {fnames})")
        if "min_cells" in want or "cell_range" in want:
            # at the last time step (e.g. broken bonds accumulate)
            if steps:
                src.UpdatePipeline(steps[-1])
            ncells = src.GetDataInformation().GetNumberOfCells()
            if ncells < want.get("min_cells", 0):
                problems.append(f"{ncells} cells at the last step < {want['min_cells']}")
            for a, (lo, hi) in want.get("cell_range", {}).items():
                arr = src.CellData.GetArray(a)
                if arr is None:
                    problems.append(f"cell array '{a}' missing for its range check")
                    continue
                r = arr.GetRange()
                if r[0] < lo or r[1] > hi:
                    problems.append(f"cell array '{a}' range {r} outside [{lo}, {hi}]")
        for a, (lo, hi) in want.get("point_range", {}).items():
            arr = src.PointData.GetArray(a)
            if arr is None:
                problems.append(f"point array '{a}' missing for its range check")
                continue
            r = arr.GetRange()
            if r[0] < lo or r[1] > hi:
                problems.append(f"point array '{a}' range {r} outside [{lo}, {hi}]")
        if want.get("render") == "none":  # arrays and steps only (e.g. a series that may be empty)
            if problems:
                failures += 1
                print(f"FAIL {name}: " + "; ".join(problems))
            else:
                print(f"OK {name}: {npts} points, arrays {pnames + cnames}, {len(steps)} steps (not rendered)")
            continue
        # render
        view = pv.CreateRenderView()
        view.ViewSize = [400, 300]
        view.Background = [1, 1, 1]
        try:
            view.UseColorPaletteForBackground = 0
        except AttributeError:
            pass
        if steps:
            view.ViewTime = steps[-1]
        shown = src
        kind = want.get("render", "surface")
        if kind == "glyph":
            shown = pv.Glyph(Input=src, GlyphType="Sphere")
            shown.ScaleArray = ["POINTS", "radius"]
            shown.ScaleFactor = 2.0
            shown.GlyphMode = "All Points"
        elif kind == "tube":
            shown = pv.Tube(Input=src)
            shown.Radius = want.get("tube_radius", 0.0) or 0.0
        elif kind == "slice":
            b = src.GetDataInformation().GetBounds()
            shown = pv.Slice(Input=src)
            shown.SliceType = "Plane"
            shown.SliceType.Origin = [0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])]
            shown.SliceType.Normal = [0, 0, 1]
        elif kind == "contour":
            shown = pv.Contour(Input=src, ContourBy=["POINTS", want["contour_array"]], Isosurfaces=[0.5])
        disp = pv.Show(shown, view)
        disp.DiffuseColor = [0.1, 0.3, 0.8]
        disp.AmbientColor = [0.1, 0.3, 0.8]
        pv.ResetCamera(view)
        png = os.path.join(run_dir, "pv_" + os.path.splitext(name)[0].replace("/", "_") + ".png")
        pv.SaveScreenshot(png, view, ImageResolution=[400, 300])
        frac, n = nonblank(png)
        if frac < 0.005:
            problems.append(f"rendered image blank ({n} non-background pixels)")
        pv.Delete(view)
        if problems:
            failures += 1
            print(f"FAIL {name}: " + "; ".join(problems))
        else:
            print(f"OK {name}: {npts} points, arrays {pnames + cnames}, {len(steps)} steps, {frac:.1%} drawn")
    # view scripts written beside the outputs must run and draw something
    import runpy
    for script in spec.get("scripts", []):
        path = os.path.join(run_dir, script)
        png = os.path.join(run_dir, "pv_script_" + script.replace("/", "_") + ".png")
        saved = sys.argv
        try:
            sys.argv = [path, "--screenshot", png]
            reset_session()
            runpy.run_path(path, run_name="__main__")
            frac, n = nonblank(png)
            if frac < 0.005:
                failures += 1
                print(f"FAIL {script}: rendered image blank ({n} pixels)")
            else:
                print(f"OK {script}: view script rendered {frac:.1%} of the image")
        except Exception as e:  # noqa: BLE001
            failures += 1
            print(f"FAIL {script}: {e!r}")
        finally:
            sys.argv = saved
    if not failures:
        print("ALL-OK")
    sys.stdout.flush()
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
