"""The metric definitions (como_core/eval/metrics.py) against hand-computed and closed-form values."""

from __future__ import annotations

import numpy as np
import pytest

from como_core.eval import metrics


def test_frechet_distance_of_gaussians_in_closed_form():
    # identical Gaussians: 0; shifted means only: the squared shift
    sigma = np.array([[2.0, 0.3], [0.3, 1.0]])
    assert metrics.frechet_distance([0, 0], sigma, [0, 0], sigma) == pytest.approx(0, abs=1e-9)
    assert metrics.frechet_distance([0, 0], sigma, [3, 4], sigma) == pytest.approx(25.0)
    # diagonal covariances: sum of (sqrt(a) - sqrt(b))² per axis
    a, b = np.diag([4.0, 1.0]), np.diag([1.0, 9.0])
    assert metrics.frechet_distance([1, 0], a, [0, 0], b) == pytest.approx(1 + (2 - 1) ** 2 + (1 - 3) ** 2)
    # 1-D: (m1 - m2)² + (s1 - s2)²
    assert metrics.frechet_distance([0.5], [[0.25]], [2.0], [[4.0]]) == pytest.approx(1.5 ** 2 + 1.5 ** 2)


def test_fid_of_samples_matches_the_population_values():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(20000, 3))
    y = rng.normal(size=(20000, 3)) * [1.0, 2.0, 1.0] + [1.0, 0.0, 0.0]
    assert metrics.fid(x, x) == pytest.approx(0, abs=1e-6)
    # 1² + (2 - 1)²
    assert metrics.fid(x, y) == pytest.approx(2.0, rel=0.05)
    assert metrics.fid(x, rng.normal(size=(20000, 3))) < 0.01


def test_fid_with_fewer_samples_than_dimensions_is_finite():
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(10, 32)), rng.normal(size=(10, 32)) + 1.0
    value = metrics.fid(x, y)
    assert np.isfinite(value) and value > metrics.fid(x, x + 1e-3)


def test_r_precision_on_a_constructed_case():
    # 32 pairs on a line: motion i sits at i, its text at i + offset[i]; the rank of text i among
    # the 32 is the number of texts at most as far from motion i as its own (hand-counted below)
    motion = np.arange(32, dtype=float)[:, None] * 10.0
    text = motion.copy()
    text[0] += 6.0           # motion 0: own text at 6, the nearest other (text 1) at 10: rank 1;
    # motion 1: text 0 is now 4 away, but its own text is 0 away: still rank 1
    text[5] += 16.0          # motion 5: own text at 16; texts 4 (10) and 6 (10) are nearer: rank 3
    text[9] += 14.0          # motion 9: own at 14; texts 8 and 10 at 10 are nearer: rank 3
    text[20] += 11.0         # motion 20: own at 11; texts 19 and 21 at 10 are nearer: rank 3
    text[30] += 21.0         # motion 30: own at 21; texts 29, 31 (10), 28 (20): rank 4
    top = metrics.r_precision(motion, text)
    # top-1: 32 - 4 (motions 5, 9, 20, 30) ; top-2: same ; top-3: 32 - 1 (motion 30)
    np.testing.assert_allclose(top, [28 / 32, 28 / 32, 31 / 32])


def test_r_precision_counts_ties_against_the_motion():
    motion = np.zeros((32, 2))
    text = np.zeros((32, 2))
    np.testing.assert_allclose(metrics.r_precision(motion, text), [0, 0, 0])


def test_r_precision_of_random_pairs_is_chance():
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=(32 * 400, 8)), rng.normal(size=(32 * 400, 8))
    np.testing.assert_allclose(metrics.r_precision(x, y, rng=rng), [1 / 32, 2 / 32, 3 / 32], atol=0.006)


def test_r_precision_drops_an_incomplete_batch_and_needs_a_full_one():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(40, 4))
    y = x.copy()
    y[32:] = 0.0                       # the last 8 pairs are wrong, but they are not scored
    np.testing.assert_allclose(metrics.r_precision(x, y), [1, 1, 1])
    with pytest.raises(ValueError):
        metrics.r_precision(x[:31], y[:31])


def test_mm_dist_diversity_and_mmodality_by_hand():
    motion = np.array([[0.0, 0.0], [3.0, 4.0]])
    text = np.array([[0.0, 1.0], [0.0, 0.0]])
    assert metrics.mm_dist(motion, text) == pytest.approx((1 + 5) / 2)
    # Diversity: two independent permutations of 2 motions: pairs (a, a) count 0, (a, b) count 5
    rng = np.random.default_rng(0)
    draws = [metrics.diversity(motion, pairs=2, rng=np.random.default_rng(s)) for s in range(200)]
    assert set(np.round(draws, 9)) <= {0.0, 5.0}
    assert 1.5 < np.mean(draws) < 3.5
    points = rng.normal(size=(300, 5))
    assert metrics.diversity(points, rng=rng) == pytest.approx(np.sqrt(2 * 5), rel=0.15)
    with pytest.raises(ValueError):
        metrics.diversity(points[:299])
    # MModality: text 1 has generations at 0, 1, 3 on a line (pairs 1, 3, 2: mean 2); text 2 all
    # the same (0)
    groups = np.array([[[0.0], [1.0], [3.0]], [[7.0], [7.0], [7.0]]])
    assert metrics.mmodality(groups) == pytest.approx((2 + 0) / 2)


def test_confidence_interval_is_guos_formula():
    mean, half = metrics.confidence_interval([1.0, 2.0, 3.0, 4.0])
    assert mean == pytest.approx(2.5)
    assert half == pytest.approx(1.96 * np.std([1, 2, 3, 4]) / 2)
    mean, half = metrics.confidence_interval([[0.1, 0.2, 0.3], [0.3, 0.4, 0.5]])
    np.testing.assert_allclose(mean, [0.2, 0.3, 0.4])
    np.testing.assert_allclose(half, 1.96 * 0.1 / np.sqrt(2) * np.ones(3))
