# SPDX-License-Identifier: GPL-3.0-or-later
"""Feature-preserving empirical mode decomposition of point clouds (CGAL Point_set_EMD_3).

Points are (n, 3) float64 arrays. Every function releases the GIL while it computes;
`callback(progress)` (progress in [0, 1]) is called now and then, and cancels the work,
raising `point_set_emd.Cancelled`, if it returns a false value other than None. Invalid input raises ValueError
with the package's message; a numerical failure raises ArithmeticError.
"""
from ._point_set_emd import (Cancelled, decompose, detect_feature_points, enhance, smooth,
                             smooth_tile, tile_plan, tiled_smooth)

__all__ = ["Cancelled", "decompose", "detect_feature_points", "enhance", "smooth", "smooth_tile",
           "tile_plan", "tiled_smooth"]
