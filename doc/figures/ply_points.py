# SPDX-License-Identifier: GPL-3.0-or-later
"""The x, y, z columns of the binary PLY files the examples write (CGAL::IO::write_PLY:
binary little-endian, double properties), for the figure scripts of this directory."""
import sys

import numpy as np


def read_binary_ply_xyz(path):
    properties = read_binary_ply(path)
    return np.stack([properties["x"], properties["y"], properties["z"]], axis=1)


def read_binary_ply(path):
    """Every vertex property of the file, by name."""
    with open(path, "rb") as f:
        names, count = [], 0
        while True:
            line = f.readline().decode("ascii").strip()
            if line.startswith("format") and "binary_little_endian" not in line:
                sys.exit("expected a binary little-endian PLY")
            if line.startswith("element vertex"):
                count = int(line.split()[2])
            elif line.startswith("property"):
                kind, name = line.split()[1:3]
                if kind != "double":
                    sys.exit("expected double properties")
                names.append(name)
            elif line == "end_header":
                break
        data = np.frombuffer(f.read(8 * len(names) * count), dtype="<f8").reshape(count, len(names))
    return {name: data[:, c] for c, name in enumerate(names)}
