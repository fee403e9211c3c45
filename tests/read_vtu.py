"""Reads a .vtu file with VTK's own XML reader and prints what it found as JSON, so the C++
tests can compare it with what evovox meant to write. Run with Debian's python3 (python3-vtk9)."""
import json
import sys

import vtk


def values(array):
    """All tuples of a VTK data array as lists (plain Python: no numpy needed)."""
    return [list(array.GetTuple(i)) for i in range(array.GetNumberOfTuples())]


reader = vtk.vtkXMLUnstructuredGridReader()
reader.SetFileName(sys.argv[1])
reader.Update()
grid = reader.GetOutput()
out = {
    "points": grid.GetNumberOfPoints(),
    "cells": grid.GetNumberOfCells(),
    "cell_types": sorted({grid.GetCellType(i) for i in range(grid.GetNumberOfCells())}),
    "coordinates": values(grid.GetPoints().GetData()),
    "connectivity_first_cell": [grid.GetCell(0).GetPointId(k) for k in range(grid.GetCell(0).GetNumberOfPoints())],
    "material": [int(t[0]) for t in values(grid.GetCellData().GetArray("material"))],
    "point_arrays": [grid.GetPointData().GetArrayName(i) for i in range(grid.GetPointData().GetNumberOfArrays())],
    "clamped": int(sum(t[0] for t in values(grid.GetPointData().GetArray("clamped")))),
    "frequencies_hz": [t[0] for t in values(grid.GetFieldData().GetArray("frequencies_hz"))],
    "voxel_size_m": grid.GetFieldData().GetArray("voxel_size_m").GetTuple(0)[0],
}
names = grid.GetFieldData().GetAbstractArray("material_names")
out["material_names"] = [names.GetValue(i) for i in range(names.GetNumberOfValues())]
mode = grid.GetPointData().GetArray("mode_01")
out["mode_01_components"] = mode.GetNumberOfComponents()
out["mode_01"] = values(mode)
json.dump(out, sys.stdout)
