# SPDX-License-Identifier: GPL-3.0-or-later
"""The Dask driver (python3 -m point_set_emd.dask_smooth) against the in-process tiled
denoising: bitwise the same result on about 1M points in the default tiles, also when a
worker is killed during the run (on about 120,000 points in 30,000-point tiles, so that the
kill lands inside a tile); and a failing run leaves no output file. Two single-threaded
local workers."""
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import point_set_emd as emd
from point_set_emd.point_files import read_points, write_ply
from test_point_set_emd import cube

distributed = pytest.importorskip("distributed")

TILE = 30000


@pytest.fixture(scope="module")
def cloud():
    p, h = cube(n_side=141, sigma=0.5)  # 119,286 points
    return p, emd.tiled_smooth(p, 15, tile_size=TILE)


def rms_to_cube(p):
    """RMS distance to the surface of the cube [-0.5, 0.5]^3."""
    a = np.abs(p) - 0.5
    outside = np.linalg.norm(np.maximum(a, 0.0), axis=1)
    inside = np.minimum(-a.max(axis=1), 0.5)
    d = np.where(a.max(axis=1) > 0, outside, inside)
    return float(np.sqrt(np.mean(d ** 2)))


def run_driver(*args):
    # the workers inherit this environment, as a LocalCluster's do: OpenBLAS picks its
    # kernels from it (OPENBLAS_CORETYPE), and other kernels round differently
    return subprocess.run([sys.executable, "-m", "point_set_emd.dask_smooth", *args],
                          capture_output=True, text=True, env=dict(os.environ))


def test_the_driver_gives_bitwise_the_tiled_result(tmp_path):
    p, h = cube(n_side=408, sigma=0.5)  # 998,784 points; default tiles of 250,000
    assert len(p) > 990000 and len(emd.tile_plan(p, 15)) == 4
    ref = emd.tiled_smooth(p, 15)
    write_ply(str(tmp_path / "in.ply"), p)
    del p
    r = run_driver(str(tmp_path / "in.ply"), str(tmp_path / "out.ply"), "--workers", "2")
    assert r.returncode == 0, r.stderr
    out = read_points(str(tmp_path / "out.ply"))
    assert np.array_equal(out, ref)
    # the same bits, and a denoising: closer to the cube's surface than the input
    noisy = read_points(str(tmp_path / "in.ply"))
    assert rms_to_cube(out) < 0.5 * rms_to_cube(noisy)


def test_a_killed_worker_does_not_change_the_result(cloud):
    from distributed import Client, LocalCluster
    from point_set_emd.dask_smooth import smooth_on_cluster
    p, ref = cloud
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill_one():
            time.sleep(4.0)  # inside the first tiles (about 10 s each)
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

        killer = threading.Thread(target=kill_one)
        killer.start()
        out = smooth_on_cluster(p, 15, client, TILE)
        killer.join()
    assert killed
    assert np.array_equal(out, ref)


def test_a_failing_run_leaves_no_output(tmp_path):
    p, _ = cube(n_side=1)  # 6 points: too few for k = 15
    write_ply(str(tmp_path / "small.ply"), p)
    r = run_driver(str(tmp_path / "small.ply"), str(tmp_path / "out.ply"), "--k", "15")
    assert r.returncode == 1
    assert "dask_smooth:" in r.stderr and "k" in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["small.ply"]


def test_ply_and_xyz_reading(tmp_path):
    p, _ = cube(n_side=5, sigma=0.3)
    np.savetxt(str(tmp_path / "a.xyz"), p, fmt="%.17g")
    assert np.array_equal(read_points(str(tmp_path / "a.xyz")), p)
    # a binary PLY with float coordinates and an extra property
    v = np.zeros(len(p), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "u1")])
    v["x"], v["y"], v["z"] = p[:, 0], p[:, 1], p[:, 2]
    with open(str(tmp_path / "b.ply"), "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\ncomment scanner\nelement vertex %d\n"
                 "property float x\nproperty float y\nproperty float z\nproperty uchar intensity\n"
                 "end_header\n" % len(p)).encode())
        v.tofile(f)
    assert np.array_equal(read_points(str(tmp_path / "b.ply")), p.astype("<f4").astype(np.float64))
    with pytest.raises(ValueError, match="PLY"):
        (tmp_path / "c.ply").write_bytes(b"not a ply\n")
        read_points(str(tmp_path / "c.ply"))
