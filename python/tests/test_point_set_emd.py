# SPDX-License-Identifier: GPL-3.0-or-later
"""The Python module against ground truth (a noisy sphere and cube) and against the
C++ functions' contracts: shapes, errors, cancellation, tiling."""
import threading

import numpy as np
import pytest

import point_set_emd as emd


def sphere(n=4000, sigma=0.0, seed=1):
    """n points on the unit sphere (a Fibonacci lattice), with Gaussian noise of
    sigma times the spacing; returns the points and the spacing."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5 ** 0.5) * i
    p = np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], axis=1)
    h = np.sqrt(4 * np.pi / n)
    rng = np.random.default_rng(seed)
    return p + rng.normal(scale=sigma * h, size=p.shape), h


def cube(n_side=30, sigma=0.0, seed=2):
    """A grid on the six faces of the unit cube [-0.5, 0.5]^3, with noise."""
    t = (np.arange(n_side) + 0.5) / n_side - 0.5
    u, v = np.meshgrid(t, t)
    u, v = u.ravel(), v.ravel()
    faces = []
    for axis in range(3):
        for side in (-0.5, 0.5):
            f = np.zeros((u.size, 3))
            f[:, axis] = side
            f[:, (axis + 1) % 3] = u
            f[:, (axis + 2) % 3] = v
            faces.append(f)
    p = np.concatenate(faces)
    h = 1.0 / n_side
    rng = np.random.default_rng(seed)
    return p + rng.normal(scale=sigma * h, size=p.shape), h


def sphere_rms(p):
    return float(np.sqrt(np.mean((np.linalg.norm(p, axis=1) - 1.0) ** 2)))


def test_smooth_brings_a_noisy_sphere_to_its_surface():
    p, h = sphere(sigma=1.0)
    out = emd.smooth(p, 15)
    assert out.shape == p.shape and out.dtype == np.float64
    assert np.isfinite(out).all()
    # the C++ tests measure about 0.16 h against 0.99 h for the noisy input
    assert sphere_rms(out) < 0.4 * sphere_rms(p)


def test_smooth_leaves_the_input_array_alone():
    p, _ = sphere(sigma=0.5)
    before = p.copy()
    emd.smooth(p, 15, number_of_passes=1, number_of_imfs=1)
    assert np.array_equal(p, before)


def test_smooth_with_normals_and_noise_level():
    p, h = sphere(sigma=1.0)
    normals = p / np.linalg.norm(p, axis=1, keepdims=True)
    out = emd.smooth(p, 15, normals=normals, noise_level=h, number_of_passes=2)
    assert sphere_rms(out) < 0.4 * sphere_rms(p)


def test_smooth_is_equivariant_under_scaling_and_translation():
    p, _ = sphere(n=2000, sigma=0.5)
    a = emd.smooth(p, 15, number_of_passes=1)
    b = emd.smooth(1000.0 * p + np.array([5e5, -3e5, 2e3]), 15, number_of_passes=1)
    b = (b - np.array([5e5, -3e5, 2e3])) / 1000.0
    assert np.max(np.abs(a - b)) < 1e-6


def test_tiled_smooth_is_smooth_for_one_tile_and_close_for_several():
    p, h = cube(n_side=40, sigma=0.5)  # 9600 points
    whole = emd.smooth(p, 15)
    assert np.array_equal(emd.tiled_smooth(p, 15), whole)  # one tile: the untiled call
    tiled = emd.tiled_smooth(p, 15, tile_size=3000)
    assert np.sqrt(np.mean(np.sum((tiled - whole) ** 2, axis=1))) < 0.1 * h


def test_decompose_returns_an_exact_decomposition():
    p, _ = sphere(n=3000, sigma=0.5)
    assert 1 <= emd.decompose(p, 15)["imfs"].shape[0] <= 3  # the C++ default, 3
    d = emd.decompose(p, 15, number_of_imfs=4)
    n = p.shape[0]
    assert d["signal"].shape == (n,) and d["residue"].shape == (n,)
    assert d["structure_measure"].shape == (n,) and d["normals"].shape == (n, 3)
    assert 1 <= d["imfs"].shape[0] <= 4 and d["imfs"].shape[1] == n
    # Eq. 5: f = sum of the IMFs + residue, to rounding
    assert np.max(np.abs(d["imfs"].sum(axis=0) + d["residue"] - d["signal"])) <= 1e-9 * np.max(np.abs(d["signal"]))
    assert np.all((d["structure_measure"] >= 0) & (d["structure_measure"] <= 1))


def test_detect_feature_points_finds_the_corners_of_a_cube():
    # as test_applications (C++): defaults d = 10, t = 4, noise 0.1 h
    p, h = cube(n_side=30, sigma=0.1)
    idx = emd.detect_feature_points(p, 15)
    assert idx.dtype == np.int64 and idx.ndim == 1 and idx.size > 0
    assert np.all((idx >= 0) & (idx < p.shape[0]))
    # distance to the nearest edge: the second smallest distance to a face plane
    d = np.sort(0.5 - np.abs(p[idx]), axis=1)[:, 1]
    assert np.mean(d < 2 * h) >= 0.9
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    found = [np.min(np.linalg.norm(p[idx] - c, axis=1)) < 3 * h for c in corners]
    assert sum(found) >= 5  # measured: 6 of 8


def test_detect_feature_points_with_fewer_than_four_imfs_defaults_to_all_of_them():
    # number_of_imfs < 4 without feature_threshold: t = number_of_imfs, as in C++
    p, _ = cube(n_side=30, sigma=0.1)
    by_default = emd.detect_feature_points(p, 15, number_of_imfs=3)
    explicit = emd.detect_feature_points(p, 15, number_of_imfs=3, feature_threshold=3)
    assert by_default.size > 0 and np.array_equal(by_default, explicit)


def test_enhance_amplifies_the_first_imf():
    p, _ = sphere(n=3000, sigma=0.5)
    out = emd.enhance(p, 15, [2.0, 1.0, 1.0])
    assert out.shape == p.shape and np.isfinite(out).all()
    # detail amplified: the points move away from the sphere, not towards it
    assert sphere_rms(out) > sphere_rms(p)


@pytest.mark.parametrize("bad, message", [
    (np.zeros((10, 2)), "(n, 3)"),
    (np.full((50, 3), np.nan), "finite"),
])
def test_invalid_input_is_a_value_error_with_the_package_message(bad, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        emd.smooth(bad, 15)


def test_bad_parameters():
    p, _ = sphere(n=500)
    with pytest.raises(ValueError, match="k"):
        emd.smooth(p, 1)
    with pytest.raises(ValueError, match="scaling"):
        emd.enhance(p, 15, [])
    with pytest.raises(TypeError, match="unexpected keyword argument 'number_of_imf'"):
        emd.smooth(p, 15, number_of_imf=2)
    with pytest.raises(TypeError, match="'number_of_passes' has the wrong type"):
        emd.smooth(p, 15, number_of_passes=-1)
    with pytest.raises(ValueError, match="number_of_passes"):
        emd.smooth(p, 15, number_of_passes=0)
    with pytest.raises(ValueError, match="normal_filter_angle"):
        emd.smooth(p, 15, normal_filter_angle=91.0)


def test_smooth_runs_the_heavy_noise_pass_as_the_cpp_function_does():
    # under heavy noise (sigma >= 0.95 h as the first pass reads it) the default is 4
    # passes, as in CGAL::emd_smooth_point_set; 3 at sigma = 0.5 h
    heavy, _ = sphere(n=3000, sigma=2.5)
    default = emd.smooth(heavy, 15)
    assert np.array_equal(default, emd.smooth(heavy, 15, number_of_passes=4))
    assert not np.array_equal(default, emd.smooth(heavy, 15, number_of_passes=3))
    light, _ = sphere(n=3000, sigma=0.5)
    assert np.array_equal(emd.smooth(light, 15), emd.smooth(light, 15, number_of_passes=3))


def test_smooth_takes_the_normal_filter_angle():
    p, _ = sphere(n=3000, sigma=1.0)
    # 0 is the default, chosen from the normals; 10 degrees is another filter
    assert np.array_equal(emd.smooth(p, 15, number_of_passes=1), emd.smooth(p, 15, number_of_passes=1, normal_filter_angle=0.0))
    assert not np.array_equal(emd.smooth(p, 15, number_of_passes=1),
                              emd.smooth(p, 15, number_of_passes=1, normal_filter_angle=10.0))


def test_callback_reports_progress_and_cancels():
    p, _ = sphere(n=3000, sigma=0.5)
    seen = []
    emd.smooth(p, 15, number_of_passes=1, callback=lambda x: seen.append(x) or True)
    assert seen and all(0.0 <= x <= 1.0 for x in seen) and seen[-1] == pytest.approx(1.0)
    with pytest.raises(emd.Cancelled):
        emd.smooth(p, 15, callback=lambda x: x < 0.3)
    printed = []
    emd.smooth(p, 15, number_of_passes=1, callback=printed.append)  # returns None: goes on
    assert printed[-1] == pytest.approx(1.0)


def test_the_gil_is_released():
    p, _ = sphere(n=20000, sigma=0.5)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        emd.smooth(p, 15, number_of_passes=1, number_of_imfs=1)
    finally:
        stop.set()
        t.join()
    # a held GIL would let the thread tick only at the few callback-free switches
    assert len(ticks) > 50
