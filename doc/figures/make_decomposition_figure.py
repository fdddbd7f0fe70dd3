#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The user manual's pictures of the decomposition and of the feature points: the
built-in noisy cube of the examples, seen from a corner.

    /usr/bin/python3 doc/figures/make_decomposition_figure.py build/examples

runs build/examples/emd_denoise_point_set and build/examples/emd_detect_feature_points
on their built-in input, and writes doc/figures/imfs.png (the IMFs, the residue and the
structure measure of the input as colour fields, drawn on the denoised points) and
doc/figures/feature_points.png (needs python3-numpy and python3-matplotlib).
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ply_points import read_binary_ply


def run(example, directory, output):
    """The example on its built-in input, in `directory`: its default output file."""
    subprocess.run([os.path.abspath(example)], cwd=directory, check=True, stdout=subprocess.DEVNULL)
    return read_binary_ply(os.path.join(directory, output))


def visible(p, eye):
    """The points of the three faces of the cube [-1, 1]^3 that face the corner `eye`,
    without those within 2 h of the hidden faces (their edges would show through)."""
    toward = p * np.sign(eye)
    return toward.min(axis=1) > -0.9


def scatter(ax, p, colours, eye, **style):
    """An orthographic view from `eye`, drawn in the order of the points (no depth sort:
    only the faces towards the eye are given)."""
    d = eye / np.linalg.norm(eye)
    u = np.cross([0.0, 0.0, 1.0], d)
    u /= np.linalg.norm(u)
    v = np.cross(d, u)
    ax.scatter(p @ u, p @ v, c=colours, s=style.pop("s", 2), linewidths=0, **style)
    ax.set_aspect("equal")
    ax.set_axis_off()


def draw_edges(ax, eye):
    """The cube's edges that the eye sees (those not at the hidden corner), thin."""
    d = eye / np.linalg.norm(eye)
    u = np.cross([0.0, 0.0, 1.0], d)
    u /= np.linalg.norm(u)
    v = np.cross(d, u)
    hidden = -np.sign(eye)
    corners = [np.array([x, y, z]) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]
    for a in corners:
        for b in corners:
            if np.sum(a != b) == 1 and tuple(a) < tuple(b) and not (a == hidden).all() and not (b == hidden).all():
                ax.plot([a @ u, b @ u], [a @ v, b @ v], color="#404040", lw=0.5)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    examples = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    eye = np.array([1.0, 0.8, 0.65])
    with tempfile.TemporaryDirectory() as tmp:
        fields = run(os.path.join(examples, "emd_denoise_point_set"), tmp, "emd_denoised.ply")
        features = run(os.path.join(examples, "emd_detect_feature_points"), tmp, "emd_features.ply")

    p = np.stack([fields["x"], fields["y"], fields["z"]], axis=1)
    front = visible(p, eye)
    panels = [("imf_1", "IMF 1 (the noise)"), ("imf_2", "IMF 2"), ("imf_3", "IMF 3"),
              ("residue", "residue r_3"), ("structure_measure", "structure measure D (Eq. 16)")]
    fig = plt.figure(figsize=(12.5, 3.2))
    for c, (name, title) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), c + 1)
        v = fields[name][front]
        if name == "structure_measure":
            lo, hi, cmap = 0.0, max(0.05, float(np.percentile(v, 99))), "viridis"
            title += ", 0 to %.2f" % hi
        else:
            hi = np.percentile(np.abs(v), 98) or 1.0
            lo, cmap = -hi, "coolwarm"
        order = np.argsort(np.abs(v))  # the strongest values drawn last, on top
        scatter(ax, p[front][order], v[order], eye, cmap=cmap, vmin=lo, vmax=hi)
        ax.set_title(title, fontsize=9)
    fig.suptitle("The decomposition of the examples' noisy cube (9602 points, σ = 0.5 h, k = 15), "
                 "drawn on the denoised points", fontsize=10)
    fig.tight_layout()
    out = os.path.join(here, "imfs.png")
    fig.savefig(out, dpi=100)
    print("wrote", out)

    q = np.stack([features["x"], features["y"], features["z"]], axis=1)
    front = visible(q, eye)
    flag = features["feature"] > 0.5
    fig = plt.figure(figsize=(4.6, 4.4))
    ax = fig.add_subplot(1, 1, 1)
    scatter(ax, q[front & ~flag], "#b0b8c0", eye, s=1.5)
    draw_edges(ax, eye)
    scatter(ax, q[front & flag], "#c00000", eye, s=12)
    ax.set_title("emd_detect_feature_points, defaults: %d feature points of %d\n(red; those on the three visible faces)" % (flag.sum(), len(q)),
                 fontsize=9)
    fig.tight_layout()
    out = os.path.join(here, "feature_points.png")
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main()
