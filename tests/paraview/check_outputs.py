"""Opens lbfea's XDMF series with ParaView's own readers, as a user does, and checks what they load
against the HDF5 files (issue 17). Run by pvpython (Debian's paraview + python3-paraview):

  pvpython check_outputs.py FILE.xmf...

For every file and every reader (the legacy "XDMF Reader", XDMFReader, and the XDMF3 readers
Xdmf3ReaderS and Xdmf3ReaderT) and at every time step the XML declares:
  - the XML has one Uniform grid per step in one temporal collection, DataItems "file.h5:/dataset",
    and each step's HDF5 file carries the step's time (attribute "time");
  - the reader reports the XML's time steps, and the step it loads carries that time;
  - one dataset (a lone block if the reader wraps it), with the point and cell count of the XML's
    topology: a 3DCoRectMesh of nz x ny x nx nodes at origin + i spacing, or a triangle mesh whose
    points and connectivity equal the HDF5 /positions and /triangles;
  - every <Attribute> present as a point array with its components (Scalar 1, Vector 3, the HDF5
    dataset's trailing dimension) and tuples (one per node), and its values equal to the HDF5
    dataset's, all of them, bit for bit (the readers copy doubles and ints; there is no arithmetic
    to lose a bit in).
Prints one line per file and reader (arrays and steps), every failure, and exits 1 on any.
"""
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

try:
    import h5py
except ImportError:
    print("check_outputs.py: this pvpython does not see h5py; install Debian's python3-h5py "
          "(scripts/setup does)", file=sys.stderr)
    sys.exit(2)

from paraview import simple as pv
from vtkmodules.numpy_interface import dataset_adapter as dsa
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet, vtkDataObject

READERS = ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT")
failures = []


def fail(where, what):
    failures.append(f"{where}: {what}")
    print(f"FAIL {where}: {what}", flush=True)


def hdf(base, item):
    """The array a Format="HDF" DataItem names ("file.h5:/dataset", relative to the .xmf)."""
    text = item.text.strip()
    name, dataset = text.split(":", 1)
    if not dataset.startswith("/"):
        raise ValueError(f"DataItem {text!r} does not name an absolute dataset (file.h5:/dataset)")
    with h5py.File(os.path.join(base, name), "r") as f:
        return np.asarray(f[dataset])


def expected_steps(path):
    """Per step of the temporal collection: time, topology, geometry and attributes from the XML,
    with the HDF5 data each DataItem points at."""
    base = os.path.dirname(os.path.abspath(path))
    root = ET.parse(path).getroot()
    collections = [g for g in root.iter("Grid") if g.get("CollectionType") == "Temporal"]
    if len(collections) != 1:
        raise ValueError(f"{len(collections)} temporal collections (want 1)")
    steps = []
    for g in collections[0].findall("Grid"):
        if g.findall(".//Grid"):
            raise ValueError(f"a grid nested in the step grid at time {g.find('Time').get('Value')}")
        s = {"time": float(g.find("Time").get("Value")), "attributes": []}
        topo, geo = g.find("Topology"), g.find("Geometry")
        s["topology"] = topo.get("TopologyType")
        if s["topology"] == "3DCoRectMesh":
            dims = [int(v) for v in topo.get("Dimensions").split()]  # nz ny nx
            origin, spacing = [np.array(d.text.split(), float) for d in geo.findall("DataItem")]
            s["dims"], s["origin"], s["spacing"] = dims, origin[::-1], spacing[::-1]  # to x y z
            s["points"] = int(np.prod(dims))
            s["cells"] = int(np.prod([max(d - 1, 1) for d in dims]))
        elif s["topology"] == "Triangle":
            s["positions"] = hdf(base, geo.find("DataItem"))
            s["triangles"] = hdf(base, topo.find("DataItem"))
            s["points"], s["cells"] = len(s["positions"]), len(s["triangles"])
        else:
            raise ValueError(f"topology {s['topology']} not checked here")
        files = {d.text.strip().split(":", 1)[0] for d in g.iter("DataItem") if d.get("Format") == "HDF"}
        for name in files:  # each step's file carries its time: the XML points at the right file
            with h5py.File(os.path.join(base, name), "r") as f:
                if "time" in f.attrs and float(f.attrs["time"]) != s["time"]:
                    raise ValueError(f"step t={s['time']:g} points at {name}, whose time is "
                                     f"{float(f.attrs['time']):g}")
        for a in g.findall("Attribute"):
            data = hdf(base, a.find("DataItem"))
            comps = {"Scalar": 1, "Vector": 3}[a.get("AttributeType")]
            s["attributes"].append((a.get("Name"), comps, data.reshape(s["points"], -1)))
        steps.append(s)
    if not steps:
        raise ValueError("no time steps")
    return steps


def open_reader(kind, path):
    if kind == "XDMFReader":
        return pv.XDMFReader(FileNames=[path])
    return getattr(pv, kind)(FileName=[path])


def the_dataset(obj):
    if obj.IsA("vtkCompositeDataSet"):
        leaves = []
        it = obj.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            leaves.append(it.GetCurrentDataObject())
            it.GoToNextItem()
        return leaves[0] if len(leaves) == 1 else None
    return obj


def check_step(where, d, s):
    if d.GetNumberOfPoints() != s["points"] or d.GetNumberOfCells() != s["cells"]:
        fail(where, f"{d.GetNumberOfPoints()} points, {d.GetNumberOfCells()} cells "
                    f"(the XML's topology: {s['points']}, {s['cells']})")
        return
    w = dsa.WrapDataObject(d)
    if s["topology"] == "3DCoRectMesh":
        nz, ny, nx = s["dims"]
        if list(d.GetDimensions()) != [nx, ny, nz]:
            fail(where, f"dimensions {list(d.GetDimensions())}, want {[nx, ny, nz]}")
        if not (np.allclose(d.GetOrigin(), s["origin"], rtol=0, atol=0)
                and np.allclose(d.GetSpacing(), s["spacing"], rtol=0, atol=0)):
            fail(where, f"origin {d.GetOrigin()} spacing {d.GetSpacing()}, "
                        f"want {list(s['origin'])} {list(s['spacing'])}")
    else:
        pts = np.asarray(w.Points)
        if not np.array_equal(pts, s["positions"]):
            fail(where, f"points differ from /positions (max {np.abs(pts - s['positions']).max()})")
        conn = np.asarray(w.Cells).reshape(-1, 4)  # legacy cell array: 3 i j k per triangle
        if not (np.all(conn[:, 0] == 3) and np.array_equal(conn[:, 1:], s["triangles"])):
            fail(where, "cells differ from /triangles")
    for name, comps, data in s["attributes"]:
        arr = d.GetPointData().GetArray(name)
        if arr is None:
            fail(where, f"no point array {name!r} (has {point_arrays(d)})")
            continue
        if arr.GetNumberOfComponents() != comps or arr.GetNumberOfComponents() != data.shape[1]:
            fail(where, f"{name}: {arr.GetNumberOfComponents()} components, want {comps} "
                        f"(HDF5 {data.shape[1]})")
            continue
        if arr.GetNumberOfTuples() != s["points"]:
            fail(where, f"{name}: {arr.GetNumberOfTuples()} tuples, want {s['points']}")
            continue
        got = np.asarray(w.PointData[name]).reshape(s["points"], -1)
        if not np.array_equal(got, data):
            bad = np.argwhere(got != data)[0]
            fail(where, f"{name}[{bad[0]}][{bad[1]}] = {got[tuple(bad)]!r}, HDF5 has "
                        f"{data[tuple(bad)]!r}")


def point_arrays(d):
    pd = d.GetPointData()
    return [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]


def check_file(path):
    try:
        steps = expected_steps(path)
    except (ValueError, KeyError, OSError, AttributeError) as e:
        fail(path, f"not a series both readers can open: {e}")
        return
    times = [s["time"] for s in steps]
    for kind in READERS:
        where = f"{path} [{kind}]"
        print(f"  opening {where}", flush=True)  # the legacy reader crashed on nested grids
        before = len(failures)
        r = open_reader(kind, path)
        got_times = list(r.TimestepValues) if len(steps) > 1 else times
        if got_times != times:
            fail(where, f"time steps {got_times}, the XML has {times}")
        seen = set()
        for s in steps:
            r.UpdatePipeline(s["time"])
            d = the_dataset(r.GetClientSideObject().GetOutputDataObject(0))
            at = f"{where} t={s['time']:g}"
            if d is None:
                fail(at, "not one dataset")
                continue
            info = r.GetClientSideObject().GetOutputDataObject(0).GetInformation()
            if info.Has(vtkDataObject.DATA_TIME_STEP()) and \
                    info.Get(vtkDataObject.DATA_TIME_STEP()) != s["time"]:
                fail(at, f"loaded the step at t={info.Get(vtkDataObject.DATA_TIME_STEP())}")
            check_step(at, d, s)
            seen.update(point_arrays(d))
        extra = sorted(seen - {a[0] for a in steps[0]["attributes"]})
        arrays = ", ".join(f"{n}({c}x{len(v)})" for n, c, v in steps[0]["attributes"])
        verdict = "ok  " if len(failures) == before else "FAIL"
        print(f"{verdict} {path:26s} {kind:13s} {len(steps)} steps "
              f"t={times[0]:g}..{times[-1]:g}  {s['points']} points {s['cells']} cells  {arrays}"
              + (f"  (also: {', '.join(extra)})" if extra else ""), flush=True)
        pv.Delete(r)


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    for path in sys.argv[1:]:
        check_file(path)
    print(f"check_outputs: {len(sys.argv) - 1} series x {len(READERS)} readers, "
          f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
