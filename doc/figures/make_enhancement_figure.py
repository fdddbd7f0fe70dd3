#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The user manual's picture of detail editing (Eq. 23): the built-in rippled sphere of
emd_enhance_point_set reconstructed with phi = (0, 0, 0), (1, 1, 1) and (2, 1, 1), seen as
the radial profile r - 1 of the points near the circle z = 0.3.

    /usr/bin/python3 doc/figures/make_enhancement_figure.py build/examples/emd_enhance_point_set

writes doc/figures/enhancement.png (needs python3-numpy and python3-matplotlib).
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ply_points import read_binary_ply_xyz


def rippled_sphere(n=30000):
    """The example's input: a Fibonacci sphere with ripples of amplitude 0.01."""
    golden = np.pi * (3.0 - np.sqrt(5.0))
    i = np.arange(n, dtype=float)
    z = 1.0 - 2.0 * (i + 0.5) / n
    r = np.sqrt(1.0 - z * z)
    x, y = r * np.cos(golden * i), r * np.sin(golden * i)
    s = 1.0 + 0.01 * np.sin(25 * x) * np.sin(25 * y) * np.sin(25 * z)
    return np.stack([s * x, s * y, s * z], axis=1)


def profile(p, band):
    """Azimuth (degrees) and r - 1 of the points of `band`, sorted by azimuth."""
    q = p[band]
    phi = np.degrees(np.arctan2(q[:, 1], q[:, 0]))
    order = np.argsort(phi)
    return phi[order], (np.linalg.norm(q, axis=1) - 1.0)[order]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    example = os.path.abspath(sys.argv[1])
    sphere = rippled_sphere()
    with tempfile.TemporaryDirectory() as tmp:
        # no arguments: the built-in sphere, k = 15; the three PLYs land in the working directory
        subprocess.run([example], cwd=tmp, check=True, stdout=subprocess.DEVNULL)
        results = [(read_binary_ply_xyz(os.path.join(tmp, name + ".ply")), label, style)
                   for name, label, style in [
                       ("emd_smoothed", "φ = (0, 0, 0): residue only", dict(color="#1f4e79", lw=1.2)),
                       ("emd_original", "φ = (1, 1, 1)", dict(color="#7f7f7f", lw=1.0)),
                       ("emd_enhanced", "φ = (2, 1, 1): first IMF doubled", dict(color="#c00000", lw=1.2))]]
    band = np.abs(sphere[:, 2] - 0.3) < 0.01  # the points keep their input order
    fig, ax = plt.subplots(figsize=(8, 3.4))
    phi, dr = profile(sphere, band)
    ax.plot(phi, dr, ".", ms=3, color="black", label="input")
    for p, label, style in results:
        phi, dr = profile(p, band)
        ax.plot(phi, dr, label=label, **style)
    ax.set_xlim(0, 90)
    ax.set_ylim(-0.02, 0.03)  # room for the legend above the curves
    ax.set_xlabel("azimuth (degrees) on the circle z = 0.3")
    ax.set_ylabel("r − 1")
    ax.legend(loc="upper center", fontsize=8, frameon=False, ncol=2)
    ax.set_title("Rippled unit sphere (ripple amplitude 0.01), 30000 points, k = 15, 3 IMFs", fontsize=10)
    fig.tight_layout()
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "enhancement.png")
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main()
