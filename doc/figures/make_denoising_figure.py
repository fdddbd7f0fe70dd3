#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The README's picture: a noisy cube (noise 0.5 h) before and after
emd_denoise_point_set, seen edge-on in a slab through the middle of the cube.

    /usr/bin/python3 doc/figures/make_denoising_figure.py build/examples/emd_denoise_point_set

writes doc/figures/denoising.png (needs python3-numpy and python3-matplotlib).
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


def noisy_cube(n=40, noise=0.5, seed=42):
    """The surface of [-1, 1]^3 on a grid of spacing h = 2/n, Gaussian noise noise*h."""
    h = 2.0 / n
    g = np.arange(n + 1)
    i, j, l = np.meshgrid(g, g, g, indexing="ij")
    on_surface = (i == 0) | (i == n) | (j == 0) | (j == n) | (l == 0) | (l == n)
    p = -1 + h * np.stack([i[on_surface], j[on_surface], l[on_surface]], axis=1).astype(float)
    rng = np.random.default_rng(seed)
    return p + rng.normal(0.0, noise * h, p.shape), h


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    example = sys.argv[1]
    noisy, h = noisy_cube()
    with tempfile.TemporaryDirectory() as tmp:
        xyz, ply = os.path.join(tmp, "noisy.xyz"), os.path.join(tmp, "denoised.ply")
        np.savetxt(xyz, noisy, fmt="%.17g")
        subprocess.run([example, xyz, ply], check=True, stdout=subprocess.DEVNULL)
        denoised = read_binary_ply_xyz(ply)
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.2), sharex=True, sharey=True)
    for ax, p, title in zip(axes, [noisy, denoised], ["noisy input (σ = 0.5 h)", "emd_smooth_point_set"]):
        slab = np.abs(p[:, 2]) < 0.8  # the vertical faces, seen along z: the edge x = y = 1 end-on
        ax.scatter(p[slab, 0], p[slab, 1], s=3, c="#1f4e79", alpha=0.5, linewidths=0)
        ax.plot([-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1], color="#c00000", lw=0.6, label="exact cube")
        ax.set_xlim(0.55, 1.08)
        ax.set_ylim(0.55, 1.08)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0].legend(loc="lower left", fontsize=8, frameon=False)
    fig.suptitle("An edge of the cube, end-on (the points of the side faces with |z| < 0.8): 9602 points, k = 15", fontsize=10)
    fig.tight_layout()
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "denoising.png")
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main()
