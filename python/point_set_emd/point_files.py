# SPDX-License-Identifier: GPL-3.0-or-later
"""Point files for the drivers: PLY (binary or ASCII) and XYZ in, binary PLY out.

A binary PLY is read through a memory map: only the (n, 3) float64 copy of its
coordinates is made. The output is written to a temporary file renamed at the end,
so that a failed run leaves no partial file.
"""
import os
import tempfile

import numpy as np

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _ply_header(f):
    if f.readline().strip() != b"ply":
        raise ValueError("not a PLY file")
    fmt, elements = None, []
    while True:
        line = f.readline()
        if not line:
            raise ValueError("PLY header without end_header")
        words = line.decode("ascii", "replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise ValueError("PLY property before any element")
            if words[1] == "list":
                elements[-1][2].append((words[4], None))
            else:
                if words[1] not in _PLY_TYPES:
                    raise ValueError("unknown PLY property type " + words[1])
                elements[-1][2].append((words[2], _PLY_TYPES[words[1]]))
        elif words[0] == "end_header":
            return fmt, elements, f.tell()


def read_points(path):
    """The (n, 3) float64 coordinates of a .ply or .xyz file."""
    if not path.lower().endswith(".ply"):
        p = np.loadtxt(path, usecols=(0, 1, 2), ndmin=2, dtype=np.float64)
        return np.ascontiguousarray(p)
    with open(path, "rb") as f:
        fmt, elements, offset = _ply_header(f)
    if not elements or elements[0][0] != "vertex":
        raise ValueError("the PLY file's first element is not 'vertex'")
    name, n, props = elements[0]
    names = [p[0] for p in props]
    if any(t is None for _, t in props):
        raise ValueError("list properties on vertices are not supported")
    for c in "xyz":
        if c not in names:
            raise ValueError("the PLY vertices have no property " + c)
    if fmt == "ascii":
        cols = [names.index(c) for c in "xyz"]
        return np.loadtxt(path, skiprows=_header_lines(path), max_rows=n, usecols=cols, ndmin=2, dtype=np.float64)
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    if order is None:
        raise ValueError("unknown PLY format " + str(fmt))
    dtype = np.dtype([(nm, order + t) for nm, t in props])
    vertices = np.memmap(path, dtype=dtype, mode="r", offset=offset, shape=(n,))
    out = np.empty((n, 3), dtype=np.float64)
    for i, c in enumerate("xyz"):
        out[:, i] = vertices[c]
    del vertices
    return out


def _header_lines(path):
    with open(path, "rb") as f:
        for i, line in enumerate(f):
            if line.strip() == b"end_header":
                return i + 1
    raise ValueError("PLY header without end_header")


def write_ply(path, points):
    """Writes the (n, 3) points as a binary little-endian PLY of doubles, atomically."""
    points = np.ascontiguousarray(points, dtype="<f8")
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".emd_", suffix=".ply", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
                     "property double x\nproperty double y\nproperty double z\nend_header\n" % len(points)).encode())
            points.tofile(f)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
