"""The emulators, the multivariate implausibility, the screening and the Sobol indices of
readings item 22 (pipeline/results/{emulator,implausibility,sobol}.py)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc
from sklearn.gaussian_process import GaussianProcessRegressor

from pipeline.results import emulator as em
from pipeline.results import implausibility as imp
from pipeline.results import sobol


def _runs(f, x: np.ndarray, n_seeds: int = 5, sd_frac: float = 0.02, seed: int = 0
          ) -> np.ndarray:
    """Per-seed outputs (p, n) of a toy simulator with mean f(x) and relative spread."""
    rng = np.random.default_rng(seed)
    m = f(x)
    return m[:, None] * (1 + sd_frac * rng.standard_normal((len(x), n_seeds)))


def test_lml_is_scikit_learns():
    x = qmc.Sobol(3, seed=1).random(32)
    e = em.fit(x, _runs(lambda u: np.exp(u[:, 0] + 0.3 * u[:, 1]), x))
    theta = e.gp.kernel_.theta + np.array([0.3, -0.2, 0.1, 0.4, -1.0])
    y = (e.y - e.y.mean()) / e.y.std()
    d2 = (x.T[:, :, None] - x.T[:, None, :]) ** 2
    mine, grad = em._lml(theta, d2, y, np.asarray(e.gp.alpha))
    ref, ref_grad = e.gp.log_marginal_likelihood(theta, eval_gradient=True)
    assert mine == pytest.approx(ref, rel=1e-9)
    np.testing.assert_allclose(grad, ref_grad, rtol=1e-6, atol=1e-8)


def test_loo_closed_form_and_known_function():
    x = qmc.Sobol(2, seed=2).random_base2(6)
    f = lambda u: np.exp(0.5 * np.sin(2 * np.pi * u[:, 0]) + u[:, 1] ** 2)  # noqa: E731
    e = em.fit(x, _runs(f, x))
    errors = e.loo()
    # the closed form is the refit without the point, at the same hyperparameters
    for i in (0, 17, 40):
        keep = np.arange(len(x)) != i
        gp = GaussianProcessRegressor(e.gp.kernel_, alpha=np.asarray(e.gp.alpha)[keep],
                                      normalize_y=False, optimizer=None)
        y_norm = (e.y - e.y.mean()) / e.y.std()
        gp.fit(x[keep], y_norm[keep])
        mu, sd = gp.predict(x[i:i + 1], return_std=True)
        sd_noisy = np.sqrt(sd[0] ** 2 + np.asarray(e.gp.alpha)[i])
        assert errors[i] == pytest.approx((y_norm[i] - mu[0]) / sd_noisy, rel=1e-5, abs=1e-6)
    assert em.loo_fraction(errors) >= em.LOO_ACCEPT
    # a smooth known function is emulated: the error off the design is small
    test = qmc.Sobol(2, seed=3).random(64)
    mean_mm, _ = e.predict_mm(test)
    assert np.max(np.abs(mean_mm / f(test) - 1)) < 0.05


def test_a_kept_fit_gives_the_same_posterior_bit_for_bit(tmp_path):
    """The memo of fitted hyperparameters: the second fit reads them and its posterior,
    predictions and LOO errors are the first's (and the unmemoised fit's), bit for bit."""
    rng = np.random.default_rng(3)
    x = rng.random((40, 3))
    rms = np.exp(np.sin(3 * x[:, :1]) + x[:, 1:2]) * (1 + 0.05 * rng.standard_normal((40, 5)))
    fresh = em.fit(x, rms, memo_dir=None)
    first = em.fit(x, rms, memo_dir=tmp_path)
    (memo,) = tmp_path.glob("*.json")
    stored = json.loads(memo.read_text())
    again = em.fit(x, rms, memo_dir=tmp_path)
    grid = rng.random((50, 3))
    for e in (first, again):
        assert np.array_equal(e.gp.kernel_.theta, fresh.gp.kernel_.theta)
        assert np.array_equal(e.gp.alpha_, fresh.gp.alpha_)
        assert np.array_equal(e.predict_mm(grid)[1], fresh.predict_mm(grid)[1])
        assert np.array_equal(e.loo(), fresh.loo())
    # the optimiser's theta (the kernel's passes through exp and log)
    np.testing.assert_allclose(stored["theta"], fresh.gp.kernel_.theta, rtol=1e-13)
    # other data, another memo
    em.fit(x, rms * 1.1, memo_dir=tmp_path)
    assert len(list(tmp_path.glob("*.json"))) == 2


def test_loo_fraction():
    assert em.loo_fraction(np.array([0.0, 1.9, -2.0, 2.1, -3.0])) == pytest.approx(0.6)


def test_joint_cut_is_the_chi2_quantile():
    # P(chi2_2 > c) = exp(-c / 2)
    assert imp.JOINT_CUT == pytest.approx(-2 * np.log(1 - imp.JOINT_QUANTILE), rel=1e-9)
    rng = np.random.default_rng(0)
    v = np.array([[1.0, 0.6], [0.6, 2.0]])
    r = rng.multivariate_normal([0, 0], v, size=200_000)
    inside = imp.quad2(r, np.broadcast_to(v, (len(r), 2, 2))) <= imp.JOINT_CUT
    assert inside.mean() == pytest.approx(imp.JOINT_QUANTILE, abs=0.001)


def _one_pair(resid: tuple[float, float], rho: float) -> imp.Screen:
    """A candidate whose two outputs miss z by ``resid`` discrepancy sds (sd 0.1 each)."""
    z = np.array([1.0, 1.0])
    mean = (z - 0.1 * np.array(resid))[None]
    seeds = imp.SeedModel(np.zeros(2), np.zeros(1))
    return imp.screen(z, mean, np.zeros((1, 2)), seeds, np.zeros(2), np.full(2, 0.01),
                      [(0, 1)], rhos=(rho,))


def test_multivariate_cut_rules_out_what_each_cut_keeps():
    # each output 2.5 sd off, in opposite directions: inside +-3 alone, against the pattern
    # a correlated discrepancy makes
    s = _one_pair((2.5, -2.5), 0.9)
    assert np.all(s.i_obs <= imp.CUT)
    m = s.joint[0.9][0, 0]
    assert m == pytest.approx((2 * 6.25 + 2 * 0.9 * 6.25) / (1 - 0.81))
    assert m > imp.JOINT_CUT and not s.kept[0]
    # the same misfit in the same direction is what the correlation expects
    same = _one_pair((2.5, 2.5), 0.9)
    assert same.kept[0]
    # without correlation the pair's misfit 12.5 is also beyond 10.6; at 2.0 sd it is not
    assert not _one_pair((2.5, -2.5), 0.0).kept[0]
    assert _one_pair((2.0, -2.0), 0.0).kept[0]


def test_quad2_box_bounds():
    rng = np.random.default_rng(1)
    v = np.array([[[1.0, 0.7], [0.7, 1.5]]] * 6)
    d = rng.normal(0, 2, size=(6, 2))
    d[0] = [0.1, -0.1]  # a box holding the origin
    half = np.abs(rng.normal(0, 1, size=(6, 2)))
    lo, hi = imp.quad2_box(d, half, v)
    t = np.linspace(-1, 1, 201)
    for i in range(6):
        g = np.stack(np.meshgrid(d[i, 0] + half[i, 0] * t, d[i, 1] + half[i, 1] * t), -1)
        q = imp.quad2(g.reshape(-1, 2), np.broadcast_to(v[i], (g.size // 2, 2, 2)))
        assert lo[i] == pytest.approx(q.min(), abs=1e-3 * (1 + q.min()))
        assert hi[i] == pytest.approx(q.max(), rel=1e-9)
    assert lo[0] == 0.0


def test_screening_size_and_spread():
    unit, drawn = imp.candidates(5, 1)
    assert len(unit) >= imp.MIN_CANDIDATES and drawn == len(unit)
    region = lambda u: u[:, 0] < 0.3  # noqa: E731
    inside, drawn = imp.candidates(5, 2, region)
    assert len(inside) >= imp.MIN_CANDIDATES and np.all(inside[:, 0] < 0.3)
    assert len(inside) / drawn == pytest.approx(0.3, abs=0.01)
    kept = inside[:, 1] < 0.5  # a region that is no box in (x0, x1) jointly either
    idx = imp.spread_design(inside, kept, 100)
    assert len(idx) == 100 and np.all(kept[idx]) and len(set(idx)) == 100

    rng = np.random.default_rng(0)
    random_gaps = [imp.min_gap(inside[rng.choice(np.flatnonzero(kept), 100, replace=False)])
                   for _ in range(20)]
    assert imp.min_gap(inside[idx]) > np.median(random_gaps)
    # spread over the region, not pushed to its rim: each fifth of x0's kept range holds
    # about a fifth of the design
    counts = np.histogram(inside[idx, 0], bins=5, range=(0, 0.3))[0]
    assert np.all((counts >= 8) & (counts <= 32)), counts


def test_emulator_recovers_a_toy_region_with_a_correlated_pair():
    # two paths of one robot: outputs that move together with x0, apart with x1
    def means(u: np.ndarray) -> np.ndarray:
        return np.column_stack([0.5 + u[:, 0] + 0.1 * u[:, 2],
                                0.3 + 1.2 * u[:, 0] + 0.8 * u[:, 1]])

    z = np.array([1.0, 1.1])
    var_obs, var_disc = (0.02 * z) ** 2, (0.05 * z) ** 2
    x = qmc.Sobol(3, seed=4).random(64)
    runs = [_runs(lambda u, j=j: means(u)[:, j], x, seed=j) for j in range(2)]
    emus = [em.fit(x, r) for r in runs]
    seeds = imp.seed_model(runs, [(0, 1)])
    assert seeds.cv2 == pytest.approx(np.full(2, 0.02 ** 2), rel=0.3)
    cand = qmc.Sobol(3, seed=5).random(4096)
    pred = [e.predict_mm(cand) for e in emus]
    mean = np.column_stack([p[0] for p in pred])
    var = np.column_stack([p[1] for p in pred])
    got = imp.screen(z, mean, var, seeds, var_obs, var_disc, [(0, 1)])
    truth = imp.screen(z, means(cand), np.zeros_like(var), seeds, var_obs, var_disc, [(0, 1)])
    assert 0.05 < truth.kept.mean() < 0.5  # a region that is neither empty nor everything
    assert np.mean(got.kept == truth.kept) > 0.97
    assert got.kept_lo.mean() <= truth.kept.mean() <= got.kept_hi.mean()
    # the joint cut does work here: some candidates pass both univariate cuts and fail it
    uni = np.all(truth.i_obs <= imp.CUT, axis=1)
    assert np.any(uni & ~truth.kept)


def test_run_implausibility_is_item_21s_plus_the_pair():
    rng = np.random.default_rng(2)
    rms = [0.5 + 0.05 * rng.standard_normal((4, 5)) for _ in range(2)]
    z, var_obs, var_disc = np.array([0.55, 0.6]), np.full(2, 0.003), np.full(2, 0.005)
    i_obs, joint, passes = imp.run_implausibility(z, rms, var_obs, var_disc, [(0, 1)])
    mean = np.column_stack([r.mean(axis=1) for r in rms])
    var = np.column_stack([r.var(axis=1, ddof=1) for r in rms])
    np.testing.assert_allclose(i_obs, np.abs(z - mean) / np.sqrt(var * 1.2 + var_obs
                                                                 + var_disc))
    c = np.cov(rms[0][1], rms[1][1]) * 1.2 + np.diag(var_obs)
    c += np.array([[1, 0.5], [0.5, 1]]) * 0.005
    r = z - mean[1]
    assert joint[0.5][1, 0] == pytest.approx(r @ np.linalg.solve(c, r))
    assert set(passes) == set(imp.RHOS)


def test_sobol_ishigami():
    a, b = 7.0, 0.1

    def ishigami(u: np.ndarray) -> np.ndarray:
        x = np.pi * (2 * u - 1)
        return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])

    first, total = sobol.indices(ishigami, 3, m=14)
    v = a ** 2 / 8 + b * np.pi ** 4 / 5 + b ** 2 * np.pi ** 8 / 18 + 0.5
    v1 = 0.5 * (1 + b * np.pi ** 4 / 5) ** 2
    v2 = a ** 2 / 8
    v13 = b ** 2 * np.pi ** 8 * (1 / 18 - 1 / 50)
    np.testing.assert_allclose(first, [v1 / v, v2 / v, 0.0], atol=0.02)
    np.testing.assert_allclose(total, [(v1 + v13) / v, v2 / v, v13 / v], atol=0.02)


def test_reads_and_stop():
    assert [imp.reads(s) for s in (0.3, 0.6, 0.9, np.nan)] == ["pinned", "narrowed", "free",
                                                               "-"]
    small = np.full((10, 4), 0.01)
    large = np.full((10, 4), 1.0)
    assert "no candidate" in imp.stop_reason(2, 0.0, large)
    assert "small" in imp.stop_reason(2, 0.3, small)
    assert "previous region" in imp.stop_reason(2, 0.95, large)
    assert "last" in imp.stop_reason(5, 0.3, large)
    assert imp.stop_reason(2, 0.3, large) == ""


def test_driver_reads_the_committed_runs():
    from pipeline.results import consistent_emulated as ce

    s = ce.setup()
    assert s.pairs == [(0, 1), (2, 3)] and len(s.inputs) == 35
    x, rms, source = ce.load_runs(s, (ce.POINTS,))
    assert x.shape == (500, 35) and np.all((x >= 0) & (x <= 1)) and not source.any()
    assert all(r.shape == (500, 5) for r in rms)
    twin = ce.default_twin(s)
    assert [t.shape for t in twin] == [(1, 5)] * 4
    i_obs, _, _ = imp.run_implausibility(s.z, twin, s.var_obs, s.var_disc, s.pairs)
    assert i_obs.shape == (1, 4) and np.all(np.isfinite(i_obs))


def test_sobol_figure_reads_the_summary(tmp_path):
    from pipeline.figures import fig_consistent_sobol as fig

    rows = [{"section": "sensitivity", "observation": ob, "input": n, "quantity": q,
             "value": v}
            for ob in ("b_kmoc", "a_kmoc") for n, v in (("x", 0.6), ("y", 0.001))
            for q in ("sobol_total", "sobol_total_log", "length_scale")]
    paths = fig.make(pd.DataFrame(rows), tmp_path)
    assert [p.suffix for p in paths] == [".png", ".pdf"] and all(p.stat().st_size for p in paths)
    assert fig.make(pd.DataFrame(rows[:0], columns=list(rows[0])), tmp_path) == []


def test_waves_design_and_members_on_a_toy():
    from madqn import history_match as hm
    from pipeline.results import consistent_emulated as ce

    def means(u: np.ndarray) -> np.ndarray:
        w = np.sin(3 * u[:, 0]) + 0.3 * np.cos(5 * u[:, 2])
        return np.column_stack([0.5 + w, 0.4 + 1.2 * w + 0.2 * u[:, 1],
                                1.0 + u[:, 1] ** 2, 1.2 + 0.8 * u[:, 1] + 0.3 * w])

    z = np.array([1.0, 1.1, 1.5, 1.7])
    s = ce.Setup([hm.Input(n, 0.0, 1.0) for n in "abc"], ["p_c", "p_s", "n_c", "n_s"], z,
                 (0.05 * z) ** 2, (0.05 * z) ** 2,
                 [("p", "circle"), ("p", "square"), ("n", "circle"), ("n", "square")],
                 [(0, 1), (2, 3)])
    x0 = qmc.Sobol(3, seed=6).random_base2(4)
    rms = [_runs(lambda u, j=j: means(u)[:, j], x0, seed=j) for j in range(4)]
    waves = ce.match(s, x0, rms, np.zeros(len(x0), int))
    assert len(waves) == 1 and waves[0].stop == ""  # wave 2 waits for wave 1's runs
    w1 = waves[0]
    assert len(w1.unit) >= imp.MIN_CANDIDATES and len(w1.design) == ce.N_DESIGN
    assert np.all(w1.result.kept[w1.design])
    lo, hi = w1.fractions["union"][1:]
    assert lo <= w1.fractions["union"][0] <= hi
    lines = [json.loads(line) for line in ce.design_lines(s, w1)]
    assert len(lines) == ce.N_DESIGN and set(lines[0]["values"]) == {"a", "b", "c"}
    # the wave's runs made: wave 2 screens inside wave 1's region; members are confirmed
    x1 = hm.to_values(s.inputs, w1.unit[w1.design])
    rms1 = [np.vstack([r, _runs(lambda u, j=j: means(u)[:, j], x1, seed=10 + j)])
            for j, r in enumerate(rms)]
    x_all, source = np.vstack([x0, x1]), np.r_[np.zeros(len(x0), int), np.ones(len(x1), int)]
    waves = ce.match(s, x_all, rms1, source, until=2)
    assert [w.number for w in waves] == [1, 2]
    assert waves[1].fractions["union"][0] <= waves[0].fractions["union"][0] + 1e-12
    chosen = ce.members(s, x_all, rms1, source, waves)
    assert len(chosen) == ce.N_MEMBERS and np.all(source[chosen] == 1)
    _, _, passes = imp.run_implausibility(z, [r[chosen] for r in rms1], s.var_obs,
                                          s.var_disc, s.pairs)
    assert np.all(np.any([passes[r] for r in imp.RHOS], axis=0))
