"""A picture of a run, for pvbatch (scripts/render is the command; see its usage there): a slice of
the flow through the box's middle coloured by speed, with velocity arrows, the box's outline, and the
particle surfaces over it (a coupled run's solid/surfaces.xmf, or a prescribed-particle run's
particles.xmf) coloured by particle id or by a surface array (e.g. deformation, where the run
writes one). Lattice units throughout.
"""
import argparse
import json
import os
import sys

from paraview import simple as pv


def parse():
    p = argparse.ArgumentParser(prog="scripts/render", description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="a run folder (lbfea run ... --out RUN)")
    p.add_argument("--out", help="the PNG to write (default RUN/render.png)")
    p.add_argument("--step", type=float, metavar="T",
                   help="the output to show, by its time in the series (the lattice step in fluid "
                        "and coupled runs; default: the last one)")
    p.add_argument("--colour", "--color", default="particle",
                   help="surface colouring: particle (default), or a surface array such as "
                        "deformation, velocities, forces (vectors by magnitude)")
    p.add_argument("--normal", choices="xyz", default="z",
                   help="the slice's normal (default z: the x-y plane, the shear plane of the "
                        "capsule cases)")
    p.add_argument("--arrows", type=int, default=-1, metavar="N",
                   help="velocity arrows on the slice at every N-th node (default: about 12 "
                        "across; 0: none)")
    p.add_argument("--size", default="1200x800", help="image size WxH in pixels")
    return p.parse_args()


def find(run, *names):
    for n in names:
        if os.path.isfile(os.path.join(run, n)):
            return os.path.join(run, n)
    return None


def fail(msg):
    print("scripts/render: " + msg, file=sys.stderr)
    sys.exit(2)


def nearest(times, t):
    if not times:
        return 0.0
    if t is None:
        return times[-1]
    best = min(times, key=lambda s: abs(s - t))
    if best != t:
        print(f"scripts/render: no output at step {t:g}; showing {best:g} "
              f"(steps {', '.join(f'{s:g}' for s in times)})", file=sys.stderr)
    return best


def main():
    a = parse()
    run = a.run
    if not os.path.isdir(run):
        fail(f"{run} is not a folder; give a run folder (lbfea run CASE --out RUN)")
    fields = find(run, "fluid/fields.xmf", "fields.xmf")
    surfaces = find(run, "solid/surfaces.xmf", "particles.xmf", "surfaces.xmf")
    if not fields and not surfaces:
        fail(f"{run} holds no fields.xmf, surfaces.xmf or particles.xmf: was [output] interval 0?")
    try:
        width, height = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        fail(f"--size {a.size}: want WxH, e.g. 1200x800")
    case, steps_run = os.path.basename(os.path.normpath(run)), None
    try:
        with open(os.path.join(run, "summary.json")) as f:
            s = json.load(f)
        case, steps_run = s.get("case", case), s.get("steps")
    except (OSError, ValueError):
        pass

    pv._DisableFirstRenderCameraReset()  # the camera is placed below, once
    view = pv.CreateView("RenderView")
    view.ViewSize = [width, height]
    view.Background = [1, 1, 1]
    view.OrientationAxesVisibility = 0
    try:  # ParaView >= 5.10 takes the background from the palette unless told otherwise
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    pv.SetActiveView(view)

    times = []
    fr = sr = None
    if fields:
        # The legacy reader: its image data carries extents, which ExtractSubset (the arrows) needs;
        # the XDMF3 reader gives a grid that ExtractSubset finds empty (ParaView 5.11).
        fr = pv.XDMFReader(FileNames=[fields])
        times = list(fr.TimestepValues) if fr.TimestepValues else [0.0]
    if surfaces:
        sr = pv.Xdmf3ReaderS(FileName=[surfaces])
        if not times:
            times = list(sr.TimestepValues) if sr.TimestepValues else [0.0]
    t = nearest(times, a.step)
    view.ViewTime = t

    if fr:
        fr.UpdatePipeline(t)
        info = fr.GetDataInformation()
        b = info.GetBounds()
        centre = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
        axis = "xyz".index(a.normal)
        flat = [b[2 * k + 1] - b[2 * k] == 0 for k in range(3)]
        if any(flat):  # a 2D run (nz = 1): the grid is its own slice
            sl = fr
            axis = flat.index(True)
        else:
            sl = pv.Slice(Input=fr)
            sl.SliceType = "Plane"
            sl.SliceType.Origin = centre
            sl.SliceType.Normal = [1.0 if k == axis else 0.0 for k in range(3)]
        d = pv.Show(sl, view)
        pv.ColorBy(d, ("POINTS", "velocity", "Magnitude"))
        lut = pv.GetColorTransferFunction("velocity")
        lut.ApplyPreset("Viridis (matplotlib)", True)
        d.RescaleTransferFunctionToDataRange(False, True)
        bar = pv.GetScalarBar(lut, view)
        bar.Title = "speed (lattice units)"
        bar.ComponentTitle = ""
        bar.TitleColor = bar.LabelColor = [0, 0, 0]
        bar.RangeLabelFormat = "%-#.2e"
        d.SetScalarBarVisibility(view, True)
        o = pv.Show(pv.Outline(Input=fr), view)
        o.AmbientColor = o.DiffuseColor = [0.3, 0.3, 0.3]
    else:
        axis, centre = 2, None

    if sr:
        sr.UpdatePipeline(t)
        names = [sr.PointData.GetArray(i).GetName() for i in range(len(sr.PointData))]
        if a.colour not in names:
            fail(f"--colour {a.colour}: {surfaces} has no such array at step {t:g} "
                 f"(it has {', '.join(names)})")
        sd = pv.Show(sr, view)
        sd.Specular = 0.3
        comps = sr.PointData[a.colour].GetNumberOfComponents()
        rng = sr.PointData[a.colour].GetRange(-1 if comps > 1 else 0)
        pv.ColorBy(sd, ("POINTS", a.colour, "Magnitude"))
        plut = pv.GetColorTransferFunction(a.colour)
        if a.colour == "particle":
            n = int(rng[1]) + 1
            plut.InterpretValuesAsCategories = 1
            plut.ApplyPreset("Brewer Qualitative Pastel1" if n <= 9 else "glasbey", True)
            plut.Annotations = sum(([str(i), str(i)] for i in range(n)), [])
        else:
            plut.ApplyPreset("Inferno (matplotlib)", True)
            sd.RescaleTransferFunctionToDataRange(False, True)
        pbar = pv.GetScalarBar(plut, view)
        pbar.Title = a.colour
        pbar.ComponentTitle = "" if comps == 1 else "(magnitude)"
        pbar.TitleColor = pbar.LabelColor = [0, 0, 0]
        pbar.WindowLocation = "Upper Left Corner"
        sd.SetScalarBarVisibility(view, a.colour != "particle" or n > 1)
        if centre is None:
            b = sr.GetDataInformation().GetBounds()
            centre = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]

    label = f"{case}, t = {t:g}" + (f" ({steps_run} steps run)" if steps_run is not None else "")
    txt = pv.Text(Text=label)
    td = pv.Show(txt, view)
    td.Color = [0, 0, 0]
    td.FontSize = 14
    td.WindowLocation = "Lower Left Corner"

    # Look at the slice along its normal, tilted a little so that the surfaces stand out over it.
    up = [0.0, 0.0, 0.0]
    up[(axis + 2) % 3] = 1.0
    pos = list(centre)
    pos[axis] += 1.0
    pos[(axis + 2) % 3] -= 0.25
    pos[(axis + 1) % 3] -= 0.12
    cam = view.GetActiveCamera()
    cam.SetFocalPoint(centre)
    cam.SetPosition(pos)
    cam.SetViewUp(up)
    cam.SetViewAngle(18)
    view.ResetCamera(False)
    cam.Zoom(1.1)  # ResetCamera leaves room for the box's bounding sphere

    # The flow's direction, which the speed alone does not show: arrows on every n-th node of the
    # slice's plane (a subsampled grid, so that they stand in rows), about 12 across, at most 4
    # spacings long (the fastest). Shown after the camera is placed: they may reach past the box.
    if fr and a.arrows != 0:
        dims = [int(round(b[2 * k + 1] - b[2 * k])) + 1 for k in range(3)]
        across = max(d for k, d in enumerate(dims) if k != axis)
        n = a.arrows if a.arrows > 0 else max(1, round(across / 12))
        sub = pv.ExtractSubset(Input=fr)
        sub.SampleRateI = sub.SampleRateJ = sub.SampleRateK = n
        src = sub
        if sl is not fr:
            src = pv.Slice(Input=sub)
            src.SliceType = "Plane"
            src.SliceType.Origin = centre
            src.SliceType.Normal = [1.0 if k == axis else 0.0 for k in range(3)]
        g = pv.Glyph(Input=src, GlyphType="Arrow")
        g.OrientationArray = ["POINTS", "velocity"]
        g.ScaleArray = ["POINTS", "velocity"]
        g.GlyphMode = "All Points"
        umax = max(lut.RGBPoints[-4], 1e-300)
        g.ScaleFactor = min(1.0 * n, 4.0) / umax
        gd = pv.Show(g, view)
        gd.ColorArrayName = ["POINTS", ""]
        gd.AmbientColor = gd.DiffuseColor = [0.15, 0.15, 0.15]

    out = a.out or os.path.join(run, "render.png")
    pv.SaveScreenshot(out, view, ImageResolution=[width, height], TransparentBackground=0)
    print(f"scripts/render: {out} ({width}x{height}, t = {t:g}"
          + (f", fields {os.path.relpath(fields, run)}" if fields else "")
          + (f", surfaces {os.path.relpath(surfaces, run)} by {a.colour}" if surfaces else "") + ")")


if __name__ == "__main__":
    main()
