"""History matching on a toy simulator whose consistent region is known (readings item 21)."""

import numpy as np
import pytest

from madqn import history_match as hm

# toy: two outputs, m = (x0, x1) in unit coordinates, a third input that nothing reads;
# z = (0.5, 0.3); the consistent region is the box |x_j - z_j| <= 3 sd (x2 free)
Z = np.array([0.5, 0.3])
VAR_SIM, VAR_OBS, N = 1e-4, 4e-3, 5
HALF = 3 * np.sqrt(VAR_SIM * (1 + 1 / N) + VAR_OBS)


def toy(wave, unit):
    mean = unit[:, :2].copy()
    return mean, np.full_like(mean, VAR_SIM)


def test_implausibility_formula_and_the_cut_includes_its_boundary():
    i = hm.implausibility(np.array([1.0]), np.array([[1.3]]), np.array([[0.04]]), 4,
                          np.array([0.02]), np.array([0.01]))
    assert i[0, 0] == pytest.approx(0.3 / np.sqrt(0.04 * 1.25 + 0.03))
    assert hm.not_implausible(np.array([[3.0, 1.0], [3.0001, 0.0]])).tolist() == [True, False]
    with pytest.raises(ValueError, match="at least 2 seeds"):
        hm.implausibility(Z, Z[None], Z[None], 1, Z, Z)


def test_waves_recover_the_known_region_with_its_boundary():
    history = hm.waves(toy, 3, Z, np.full(2, VAR_OBS), np.zeros(2), n_points=128, n_seeds=N,
                       seed=3)
    assert history[-1].stop  # stopped by its rule
    unit = np.concatenate([w.unit for w in history])
    keep = np.concatenate([w.keep for w in history])
    inside = np.all(np.abs(unit[:, :2] - Z) <= HALF + 1e-12, axis=1)
    assert np.array_equal(keep, inside)  # every point judged as the region says
    kept = unit[keep]
    # the kept points reach the region's boundary on the pinned inputs (within 0.05)
    np.testing.assert_allclose(np.stack([kept.min(0), kept.max(0)])[:, :2],
                               np.stack([Z - HALF, Z + HALF]), atol=0.05)
    box = hm.refocus(unit, keep)
    # the region left holds the kept points, and the free input stays free
    assert np.all(box[0] <= kept.min(0)) and np.all(box[1] >= kept.max(0))
    assert box[0, 2] < 0.1 and box[1, 2] > 0.9
    # later waves were drawn inside the region the earlier left
    assert hm.box_volume(history[-1].box) < 0.2 and len(history) >= 2


def test_stop_rule_and_the_no_consistent_point_path():
    assert hm.stop_reason(1, np.array([True] * 95 + [False] * 5)).startswith("wave 1 kept 95%")
    assert hm.stop_reason(2, np.array([True, False])) == ""
    assert "last" in hm.stop_reason(5, np.array([True, False]))
    far = hm.waves(toy, 3, np.array([2.0, 0.3]), np.full(2, VAR_OBS), np.zeros(2),
                   n_points=16, n_seeds=N)
    assert len(far) == 1 and far[0].stop == "wave 1: no point is not implausible"
    assert hm.refocus(far[0].unit, far[0].keep) is None
    words = hm.unreached(np.array([2.0, 0.3]), far[0].mean, far[0].i_obs, ["a", "b"])
    assert words[0].startswith("a: smallest I") and "against 2" in words[0]


def test_refocus_widens_the_kept_range_by_one_gap_and_stays_in_the_drawn_box():
    unit = np.array([[0.2, 0.5], [0.4, 0.55], [0.6, 0.6], [0.9, 0.95]])
    keep = np.array([True, True, True, False])
    box = hm.refocus(unit, keep, np.array([[0.1, 0.45], [1.0, 1.0]]))
    # three kept points span 0.4 and 0.1: one gap (0.2, 0.05) on each side, clipped
    np.testing.assert_allclose(box, [[0.1, 0.45], [0.8, 0.65]])
    # one kept point says nothing of the region's extent: the whole drawn box
    np.testing.assert_array_equal(hm.refocus(unit, [True, False, False, False]),
                                  [[0, 0], [1, 1]])
    # the widened range is unbiased: k uniform points on [0.3, 0.7] give it on average
    rng = np.random.default_rng(0)
    boxes = np.array([hm.refocus(rng.uniform(0.3, 0.7, (5, 1)), np.ones(5, bool))[:, 0]
                      for _ in range(4000)])
    np.testing.assert_allclose(boxes.mean(axis=0), [0.3, 0.7], atol=0.005)


def test_design_scaling_and_log_inputs():
    inp = hm.Input("k", 0.3, 60.0, log=True)
    assert inp.scale(np.array([0.0, 0.5, 1.0])) == pytest.approx([0.3, np.sqrt(18.0), 60.0])
    assert inp.unscale(inp.scale(np.array([0.25]))) == pytest.approx([0.25])
    pts = hm.design(20, 2, 1, np.array([[0.2, 0.0], [0.4, 0.5]]))
    assert pts.shape == (20, 2) and pts[:, 0].min() >= 0.2 and pts[:, 0].max() <= 0.4
    assert hm.design(8, 2, 1, method="lhs").shape == (8, 2)
    with pytest.raises(ValueError, match="low > 0"):
        hm.Input("k", 0.0, 1.0, log=True)
    with pytest.raises(ValueError, match="unknown design method"):
        hm.design(4, 2, 0, method="grid")


def test_maximin_spreads_members_and_keeps_all_when_few():
    pts = np.array([[0.5, 0.5], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.51, 0.5], [1.0, 0.0]])
    chosen = hm.maximin(pts, 5)
    assert chosen[0] == 0  # nearest the centroid first
    assert set(chosen) == {0, 1, 2, 3, 5}  # the corners before the near-duplicate
    assert hm.maximin(pts[:3], 8).tolist() == [0, 1, 2]


def test_split_finds_the_parameter_and_threshold():
    names = ["noise_mm", "k_cable"]
    values = np.array([[0.05, 5.0], [0.08, 50.0], [0.15, 6.0], [0.19, 40.0]])
    unit = (values - values.min(0)) / np.ptp(values, 0)
    s = hm.split(names, values, unit, ["holds", "holds", "contradicted", "contradicted"])
    assert (s.name, s.below, s.above, s.correct) == ("noise_mm", "holds", "contradicted", 4)
    assert s.threshold == pytest.approx(0.115)
    assert "noise_mm <= 0.115" in str(s)
    # holds against inconclusive when nothing is contradicted
    t = hm.split(names, values, unit, ["inconclusive", "holds", "inconclusive", "holds"])
    assert t.name == "k_cable" and t.below == "inconclusive" and t.correct == 4
    assert hm.split(names, values, unit, ["holds"] * 4) is None
