"""Opens a run's XDMF sidecar in ParaView (pvpython, no display) as a user would, and checks it
against the run's HDF5 file read with h5py.

Usage: pvpython paraview_open.py RUN.xdmf RUN.h5
For the default reader (OpenDataFile) and for each of ParaView's Xdmf3 readers (S and T):
  - the time steps are the stored times, exactly (as doubles);
  - at the first and the last step: one point and one vertex cell per bead, the points are
    the stored positions (bitwise), and the arrays velocity, angular_velocity (3 components),
    species, diameter and id (1 component) hold the stored values (bitwise).
Prints one line per reader and exits 1 on the first mismatch. Reader warnings go to stderr,
where the calling test looks for them.
"""
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import OpenDataFile, Xdmf3ReaderS, Xdmf3ReaderT
from vtkmodules.numpy_interface import dataset_adapter as dsa


def element(f, name, frame):
    """An H5MD element's values at a frame: time-dependent (value) or time-independent."""
    o = f["/particles/all/" + name]
    return o["value"][frame] if isinstance(o, h5py.Group) else o[()]


def fail(msg):
    print("FAIL " + msg)
    sys.exit(1)


def check_reader(label, reader, h5):
    with h5py.File(h5, "r") as f:
        times = f["/particles/all/position/time"][()]
        frames = len(times)
        n = f["/particles/all/position/value"].shape[1]
        reader.UpdatePipelineInformation()
        steps = np.array(reader.TimestepValues, dtype=float)
        if len(steps) != frames or not np.array_equal(steps, times):
            fail("%s: time steps %r, stored %r" % (label, steps[:4], times[:4]))
        for k in (0, frames - 1):
            reader.UpdatePipeline(times[k])
            data = dsa.WrapDataObject(servermanager.Fetch(reader))
            if data.GetNumberOfPoints() != n or data.GetNumberOfCells() != n:
                fail("%s: t = %r: %d points, %d cells, expected %d beads" %
                     (label, times[k], data.GetNumberOfPoints(), data.GetNumberOfCells(), n))
            if not np.array_equal(np.asarray(data.Points), f["/particles/all/position/value"][k]):
                fail("%s: t = %r: point coordinates differ from the stored positions" % (label, times[k]))
            for name, comps in (("velocity", 3), ("angular_velocity", 3), ("species", 1), ("diameter", 1), ("id", 1)):
                arr = data.PointData[name]
                if arr is None or isinstance(arr, dsa.VTKNoneArray):
                    fail("%s: t = %r: no point array %s (arrays: %s)" % (label, times[k], name, data.PointData.keys()))
                a = np.asarray(arr)
                got = a.shape[1] if a.ndim == 2 else 1
                if got != comps:
                    fail("%s: %s has %d components, expected %d" % (label, name, got, comps))
                want = element(f, name, k)
                if not np.array_equal(a.reshape(want.shape), want):
                    fail("%s: t = %r: %s differs from the stored values" % (label, times[k], name))
        print("PASS %s: %d steps, %d beads at the first and last, arrays %s" %
              (label, frames, n, ", ".join(sorted(data.PointData.keys()))))


def main(xdmf, h5):
    default = OpenDataFile(xdmf)
    check_reader("default reader (%s)" % default.GetXMLName(), default, h5)
    check_reader("Xdmf3ReaderS", Xdmf3ReaderS(FileName=[xdmf]), h5)
    check_reader("Xdmf3ReaderT", Xdmf3ReaderT(FileName=[xdmf]), h5)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
