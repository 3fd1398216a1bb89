"""Opens granflow's fields.xdmf files with both of ParaView's XDMF readers (the legacy
"XDMF Reader" and the newer Xdmf3ReaderS) and checks, against h5py's reading of fields.h5, that
every field and its standard error arrive with the right number of components and the right
values, on a grid of the right points. 2D fields come from tests/data/lammps_2d/falling.dump
(the 2D LAMMPS run), 3D fields from the same dump read with --dimension 3, and a running-window
series (temporal collection) from the 2D one.

Run by pvbatch (Debian's python3-paraview), which has numpy and the system's h5py:
    pvbatch check_paraview.py GRANFLOW_BINARY SOURCE_DIR WORKDIR"""
import os
import subprocess
import sys

import h5py
import numpy as np
from paraview.simple import XDMFReader, Xdmf3ReaderS, UpdatePipeline
from vtk.util.numpy_support import vtk_to_numpy

binary, source, workdir = sys.argv[1:4]
os.makedirs(workdir, exist_ok=True)
dump = os.path.join(source, "tests/data/lammps_2d/falling.dump")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def cg(name, *extra):
    out = os.path.join(workdir, name + ".h5")
    subprocess.run([binary, "cg", dump, "--dt", "4e-7", "-o", out, *extra], check=True,
                   stdout=subprocess.DEVNULL)
    return out


def expected(h5path):
    """Every array the XDMF should carry: name -> values (points x components, x fastest), as
    VTK stores them, padded to 3 (3x3) components in 2D."""
    out = {}
    with h5py.File(h5path, "r") as f:
        dim = len(f["grid"])
        coords = [f["grid"][a][...] for a in "xyz"[:dim]]
        for name, grp in f["fields"].items():
            for part in ("mean", "stderr"):
                if part not in grp:
                    continue
                v = grp[part][...]
                rank = v.ndim - dim
                if rank == 1 and dim == 2:
                    v = np.concatenate([v, np.zeros(v.shape[:-1] + (1,))], axis=-1)
                if rank == 2 and dim == 2:
                    p = np.zeros(v.shape[:-2] + (3, 3))
                    p[..., :2, :2] = v
                    v = p
                comps = 1 if rank == 0 else (3 if rank == 1 else 9)
                out[name + ("" if part == "mean" else "_stderr")] = v.reshape(-1, comps)
    if dim == 2:
        coords.append(np.zeros(1))
    return out, coords


def read_with(reader, path):
    # A path with a directory part: the newer reader, given a bare file name, joins the name
    # itself to the .h5's (README, "Open your results in ...").
    r = (XDMFReader(FileNames=[path]) if reader == "legacy" else Xdmf3ReaderS(FileName=[path]))
    UpdatePipeline(proxy=r)
    # The reader's own output (pvbatch runs it in this process). servermanager.Fetch would pass
    # it through ParaView 5.11's client reduction (vtkAppendRectilinearGrid), which returns
    # coordinate arrays as long as the point count with garbage past the grid, and crashes on
    # the Xdmf3 reader's temporal collections, whatever the file.
    data = r.GetClientSideObject().GetOutputDataObject(0)
    if data is not None and data.IsA("vtkMultiBlockDataSet"):
        data = data.GetBlock(0)
    return r, data


def compare(xdmf, h5path):
    want, coords = expected(h5path)
    for reader in ("legacy", "xdmf3"):
        tag = f"{os.path.basename(xdmf)} ({reader})"
        try:
            _, data = read_with(reader, xdmf)
        except Exception as e:  # a reader that throws is a failure to report, not a crash
            check(False, f"{tag}: {e}")
            continue
        check(data is not None and data.IsA("vtkRectilinearGrid"), f"{tag}: a rectilinear grid")
        if data is None or not data.IsA("vtkRectilinearGrid"):
            continue
        got_coords = [vtk_to_numpy(c) for c in (data.GetXCoordinates(), data.GetYCoordinates(),
                                                data.GetZCoordinates())]
        for a in range(3):
            check(np.array_equal(got_coords[a], coords[a]), f"{tag}: {'xyz'[a]} coordinates")
        pd = data.GetPointData()
        names = {pd.GetArrayName(k) for k in range(pd.GetNumberOfArrays())}
        check(names == set(want), f"{tag}: arrays {sorted(names ^ set(want))} differ")
        for name, v in want.items():
            a = pd.GetArray(name)
            if a is None:
                continue
            got = vtk_to_numpy(a).reshape(v.shape[0], -1)
            check(got.shape == v.shape, f"{tag}: {name} shape {got.shape}, expected {v.shape}")
            if got.shape == v.shape:
                check(np.array_equal(got, v, equal_nan=True), f"{tag}: {name} values")


two = cg("pv2d")
compare(os.path.join(workdir, "pv2d.xdmf"), two)
three = cg("pv3d", "--dimension", "3", "--spacing", "0.002,0.002,0.001")
compare(os.path.join(workdir, "pv3d.xdmf"), three)
# A temporal collection over running windows: one time step per window, each as its file.
subprocess.run([binary, "cg", dump, "--dt", "4e-7", "--window", "0.004", "-o",
                os.path.join(workdir, "pvseries.h5")], check=True, stdout=subprocess.DEVNULL)
# Each window at its time, through the readers' data information.
windows = []
for w in (0, 1):
    with h5py.File(os.path.join(workdir, f"pvseries_{w:04d}.h5"), "r") as f:
        speed = f["fields/speed/mean"][...]
        windows.append((0.5 * (f.attrs["t_first_s"] + f.attrs["t_last_s"]),
                        (np.nanmin(speed), np.nanmax(speed))))
for reader in ("legacy", "xdmf3"):
    path = os.path.join(workdir, "pvseries_series.xdmf")
    r = XDMFReader(FileNames=[path]) if reader == "legacy" else Xdmf3ReaderS(FileName=[path])
    times = list(r.TimestepValues) if r.TimestepValues else []
    check(np.allclose(times, [t for t, _ in windows], rtol=1e-12, atol=0),
          f"series ({reader}): times {times}, expected {[t for t, _ in windows]}")
    for t, (lo, hi) in windows:
        r.UpdatePipeline(time=t)
        info = r.GetDataInformation()
        check(info.GetNumberOfPoints() == speed.size, f"series ({reader}) t = {t}: points")
        got = r.PointData["speed"].GetRange() if "speed" in r.PointData.keys() else None
        check(got is not None and np.allclose(got, (lo, hi), rtol=1e-12, atol=0),
              f"series ({reader}) t = {t}: speed range {got}, expected {(lo, hi)}")
        check("velocity" in r.PointData.keys() and
              r.PointData["velocity"].GetNumberOfComponents() == 3,
              f"series ({reader}) t = {t}: velocity with 3 components")

if failures:
    print("ParaView check failed:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("ParaView: both XDMF readers give every field of fields.h5 (2D, 3D, series)")
