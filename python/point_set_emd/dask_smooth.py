# SPDX-License-Identifier: GPL-3.0-or-later
"""Denoises a large point cloud tile by tile on a Dask cluster.

    python3 -m point_set_emd.dask_smooth in.ply out.ply [--k 15] [--tile-points N]
                                         [--halo-width H] [--scheduler tcp://host:8786]

The tiles are those of tiled_smooth() (CGAL::emd_smooth_point_set_in_tiles): each tile,
with its halo, is one task, and only its own points are kept, so the output is bitwise
that of tiled_smooth() on one machine. Without --scheduler a LocalCluster of two
single-threaded workers runs on this machine. A task whose worker dies is run again
elsewhere; a tile that fails stops the run with its number and reason, and no output
file is written.
"""
import argparse
import sys
import time

import numpy as np

from . import _point_set_emd as _emd
from .point_files import read_points, write_ply


def _run_tile(points, k):
    return _emd.smooth_tile(points, k)


def _peak_rss_mib():
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def smooth_on_cluster(points, k, client, tile_points=None, halo_width=None, retries=3, log=None):
    """The tiled denoising of `points` ((n, 3) float64) with the tasks on `client`;
    `tile_points` and `halo_width` None: tiled_smooth()'s defaults."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    kw = {}
    if tile_points is not None:
        kw["tile_size"] = tile_points
    if halo_width is not None:
        kw["halo_width"] = halo_width
    plan = _emd.tile_plan(points, k, **kw)
    futures = {}
    for t, (idx, own) in enumerate(plan):
        # The tile's points go in the task itself, not scattered to one worker: if that
        # worker dies, the scheduler can send the task, data and all, to another.
        futures[client.submit(_run_tile, points[idx], k, key="emd-tile-%d-%d" % (t, time.time_ns()),
                              retries=retries, pure=False)] = t
    from distributed import as_completed
    out = np.empty_like(points)
    done = 0
    for future in as_completed(futures):
        t = futures[future]
        idx, own = plan[t]
        try:
            result = future.result()
        except Exception as e:
            for f in futures:
                f.cancel()
            raise RuntimeError("tile %d of %d (%d points with its halo): %s" % (t, len(plan), len(idx), e)) from e
        out[idx[own]] = result[own]
        done += 1
        if log:
            log("tile %d of %d done (%d/%d)" % (t, len(plan), done, len(plan)))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m point_set_emd.dask_smooth", description=__doc__.split("\n")[0])
    parser.add_argument("input", help="a .ply (binary or ASCII) or .xyz file")
    parser.add_argument("output", help="the denoised points, a binary PLY")
    parser.add_argument("--k", type=int, default=15, help="neighbours (default 15)")
    parser.add_argument("--tile-points", type=int, default=None,
                        help="own points per tile (default: tiled_smooth()'s)")
    parser.add_argument("--halo-width", type=float, default=None, help="halo, a length (default 16 spacings)")
    parser.add_argument("--scheduler", default=None, help="address of a dask scheduler (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    args = parser.parse_args(argv)
    from distributed import Client, LocalCluster

    def log(message):
        print(message, file=sys.stderr, flush=True)

    try:
        points = read_points(args.input)
        log("%s: %d points" % (args.input, len(points)))
        if args.scheduler:
            client, cluster = Client(args.scheduler), None
        else:
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        try:
            start = time.time()
            out = smooth_on_cluster(points, args.k, client, args.tile_points, args.halo_width, log=log)
            peaks = client.run(_peak_rss_mib)
            log("%.1f s; peak memory of the workers: %s MiB" %
                (time.time() - start, ", ".join("%.0f" % v for v in peaks.values())))
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        write_ply(args.output, out)
        log("wrote " + args.output)
        return 0
    except (ValueError, RuntimeError, OSError) as e:
        log("dask_smooth: " + str(e))
        return 1


if __name__ == "__main__":
    sys.exit(main())
