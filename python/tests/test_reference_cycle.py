"""The PyTorch reference of the planning cycle (python/aimppi/reference):
its pieces against hand-computed values and independent oracles, and small
whole cycles with the shipped model."""
import math
import os
import unittest

import numpy as np
import torch

from aimppi.reference import cycle, scene as sc

MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "models", "garpm.safetensors")


class Dynamics(unittest.TestCase):
    def test_one_step_by_hand(self):
        vp = sc.VehicleParams()
        init = [1.0, 2.0, 0.1, 5.0, 0.1]
        # accel 10 clamps to max_accel 3, steering rate -2 to -0.7
        s, ea, er = cycle.rollout_bicycle(vp, 0.1, init, torch.tensor([[10.0]]),
                                          torch.tensor([[-2.0]]))
        x = 1.0 + 5.0 * math.cos(0.1) * 0.1
        y = 2.0 + 5.0 * math.sin(0.1) * 0.1
        h = 0.1 + 5.0 * math.tan(0.1) / 2.9 * 0.1
        self.assertAlmostEqual(float(s[0, 1, 0]), x, places=5)
        self.assertAlmostEqual(float(s[1, 1, 0]), y, places=5)
        self.assertAlmostEqual(float(s[2, 1, 0]), h, places=5)
        self.assertAlmostEqual(float(s[3, 1, 0]), 5.3, places=5)
        self.assertAlmostEqual(float(s[4, 1, 0]), 0.1 - 0.07, places=5)
        self.assertAlmostEqual(float(ea[0, 0]), 3.0, places=3)
        self.assertAlmostEqual(float(er[0, 0]), -0.7, places=3)

    def test_matches_double_reference_and_clamps(self):
        vp = sc.VehicleParams()
        g = torch.Generator().manual_seed(3)
        a = 4.0 * torch.randn(40, 5, generator=g)
        r = 1.0 * torch.randn(40, 5, generator=g)
        init = [0.0, 0.0, 0.2, 2.0, 0.0]
        s, ea, er = cycle.rollout_bicycle(vp, 0.1, init, a, r)
        self.assertTrue(bool((s[3] >= 0).all()) and bool((s[3] <= vp.max_speed).all()))
        self.assertTrue(bool((s[4].abs() <= vp.max_steering + 1e-6).all()))
        for i in range(5):
            st = np.array(init)
            for k in range(40):
                st, eff = sc.step_bicycle(vp, st, (float(a[k, i]), float(r[k, i])), 0.1)
                self.assertAlmostEqual(float(ea[k, i]), eff[0], places=2)
            np.testing.assert_allclose(s[:, 40, i].numpy(), st, atol=2e-3)


class Disk(unittest.TestCase):
    def test_centred_closed_form(self):
        b = torch.tensor([0.5, 1.0, 2.0, 4.0], dtype=torch.float64)
        p = cycle.disk_probability(torch.zeros(4, dtype=torch.float64), b, dtype=torch.float64)
        np.testing.assert_allclose(p.numpy(), 1.0 - np.exp(-0.5 * b.numpy() ** 2), atol=1e-9)

    def test_against_noncentral_chi2(self):
        from scipy.stats import ncx2
        for b in (0.7, 2.0, 4.2687):
            a = torch.linspace(0.0, b + 8.0, 801, dtype=torch.float64)
            ref = ncx2.cdf(b * b, 2, a.numpy() ** 2)
            q = cycle.disk_probability(a, b, dtype=torch.float64).numpy()
            self.assertLess(np.abs(q - ref).max(), 1e-8, b)
            t = cycle.DiskTable(b)(a.float()).double().numpy()
            self.assertLess(np.abs(t - ref).max(), 1e-6, b)
        # a value by hand: a = b = 1, 1 - Q1(1, 1) = 0.2671 (tables of the Marcum Q)
        one = torch.tensor([1.0], dtype=torch.float64)
        self.assertAlmostEqual(float(cycle.disk_probability(one, 1.0, dtype=torch.float64)),
                               float(ncx2.cdf(1.0, 2, 1.0)), places=9)
        self.assertAlmostEqual(float(ncx2.cdf(1.0, 2, 1.0)), 0.2671, places=3)

    def test_far_is_zero_and_mixture(self):
        geom = {"ego_offsets": [0.0], "agent_offsets": [0.0], "radius": 1.0, "sigma": 0.5}
        ego = torch.zeros(1, 2, 3)
        agents = torch.tensor([[[[0.0, 0.0, 0.0], [50.0, 0.0, 0.0]]],
                               [[[50.0, 0.0, 0.0], [50.0, 0.0, 0.0]]]])  # [A=2, B=1, T=2, 3]
        w = torch.ones(2, 1, 2)
        pj = cycle.joint_probability(ego, agents, w, geom)[0]
        self.assertAlmostEqual(float(pj[0]), 1.0 - math.exp(-0.5 * 4.0), places=5)
        self.assertEqual(float(pj[1]), 0.0)
        # two independent agents at the centre: 1 - (1-p)^2
        agents2 = torch.zeros(2, 1, 1, 3)
        p1 = 1.0 - math.exp(-2.0)
        pj2 = cycle.joint_probability(torch.zeros(1, 1, 3), agents2, torch.ones(2, 1, 1), geom)
        self.assertAlmostEqual(float(pj2[0, 0]), 1.0 - (1.0 - p1) ** 2, places=5)


class Weights(unittest.TestCase):
    def test_mixture_weights(self):
        ll = torch.tensor([[-1.0, -2.0], [-3.0, -0.5]])  # [B=2, K=2]
        w = cycle.mixture_weights(ll)
        run = np.array([[-1.0, -3.0], [-3.0, -3.5]])
        e = np.exp(run - run.max(0))
        np.testing.assert_allclose(w.numpy(), e / e.sum(0), atol=1e-6)
        inf = cycle.mixture_weights(torch.full((4, 3), -float("inf")))
        np.testing.assert_allclose(inf.numpy(), 0.25)

    def test_adaptive_temperature_hits_target_ess(self):
        cost = torch.linspace(0.0, 500.0, 1024) ** 1.3
        w, beta, rho, ess = cycle.adaptive_weights(cost, cycle.Options())
        self.assertAlmostEqual(float(w.sum()), 1.0, places=4)
        self.assertEqual(rho, 0.0)
        self.assertGreater(ess, 0.9 * 0.03 * 1024)
        self.assertLess(ess, 1.2 * 0.03 * 1024)


def mppi_like_states(seed, M=1024, T=40, speed=7.0):
    """Bicycle rollouts of M perturbed zero warm starts (the noise std of the
    options, sample 0 unperturbed): what the planner clusters."""
    o, vp = cycle.Options(), sc.VehicleParams()
    g = torch.Generator().manual_seed(seed)
    a = o.noise_accel_std * torch.randn(T, M, generator=g)
    r = o.noise_steering_rate_std * torch.randn(T, M, generator=g)
    a[:, 0] = 0.0
    r[:, 0] = 0.0
    states, _, _ = cycle.rollout_bicycle(vp, o.dt, [0.0, 0.0, 0.0, speed, 0.0], a, r)
    return states


class Clustering(unittest.TestCase):
    def test_hashed_uniform_is_splitmix64(self):
        # splitmix64 from state 0: the published first outputs
        self.assertEqual(cycle.hashed_uniform(0, 0), (0xE220A8397B1DCDAF >> 11) * 2.0 ** -53)
        self.assertEqual(cycle.hashed_uniform(0, 1), (0x6E789E6AA1B965F4 >> 11) * 2.0 ** -53)
        # against numpy's wrapping uint64 arithmetic, with a seed near 2^64
        with np.errstate(over="ignore"):
            for seed in (0x5eed ^ 0x6b6d65616e74, 2 ** 64 - 3):
                for c in range(1, 20):
                    z = np.uint64(seed) + np.uint64(0x9e3779b97f4a7c15) * np.uint64(c + 1)
                    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xbf58476d1ce4e5b9)
                    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94d049bb133111eb)
                    z ^= z >> np.uint64(31)
                    u = cycle.hashed_uniform(seed, c)
                    self.assertEqual(u, int(z >> np.uint64(11)) * 2.0 ** -53)
                    self.assertTrue(0.0 <= u < 1.0)
        # interaction.cpp's seed: mppi.seed ^ (0x6b6d65616e73 + cycle)
        self.assertEqual(cycle.kmeans_seed(0x5eed, 1), 0x5eed ^ 0x6b6d65616e74)

    def test_features_are_box_centres_at_token_boundaries(self):
        T, M = 40, 3
        states = torch.zeros(5, T + 1, M)
        steps = torch.arange(T + 1, dtype=torch.float32)
        states[0] = steps[:, None] * torch.tensor([1.0, 2.0, 0.5])
        states[1] = -steps[:, None] * 0.1
        states[2] = steps[:, None] * 0.01
        f = cycle.kmeans_features(states, 1.4, 8)
        self.assertEqual(tuple(f.shape), (3, 16))
        for i in range(M):
            for t in range(8):
                k = 5 * (t + 1)          # 0.5 s, 1.0 s, ..., 4.0 s
                h = 0.01 * k
                x = k * [1.0, 2.0, 0.5][i] + 1.4 * math.cos(h)
                y = -0.1 * k + 1.4 * math.sin(h)
                self.assertAlmostEqual(float(f[i, 2 * t]), x, places=4)
                self.assertAlmostEqual(float(f[i, 2 * t + 1]), y, places=4)

    def test_kmeans_pp_start_follows_the_hashed_uniforms(self):
        # an oracle in plain Python: squared distances accumulated in order
        g = torch.Generator().manual_seed(5)
        f = torch.randn(50, 4, generator=g) * torch.tensor([1.0, 3.0, 0.3, 2.0])
        seed = cycle.kmeans_seed(0x5eed, 7)
        picks = cycle.kmeans_pp_start(f, 6, seed)
        rows = f.double().tolist()
        d2 = lambda p, q: sum((a - b) ** 2 for a, b in zip(p, q))
        expect, mind = [0], [d2(r, rows[0]) for r in rows]
        for c in range(1, 6):
            target = cycle.hashed_uniform(seed, c) * sum(mind)
            acc, pick = 0.0, len(rows) - 1
            for i, m in enumerate(mind):
                acc += m
                if acc > target:
                    pick = i
                    break
            expect.append(pick)
            mind = [min(m, d2(r, rows[pick])) for m, r in zip(mind, rows)]
        self.assertEqual(picks, expect)
        self.assertEqual(len(set(picks)), 6)          # a chosen centre has weight 0
        # another seed, another start
        self.assertNotEqual(cycle.kmeans_pp_start(f, 6, cycle.kmeans_seed(0x5eed, 8)), picks)

    def test_separated_groups_deterministic(self):
        g = torch.Generator().manual_seed(0)
        centres = torch.tensor([[0.0, 0.0], [30.0, 5.0], [-30.0, -5.0]])
        lab = torch.arange(300) % 3
        f = centres[lab].repeat(1, 8) + 0.1 * torch.randn(300, 16, generator=g)
        seed = cycle.kmeans_seed(0x5eed, 1)
        r1 = cycle.kmeans(f, 3, 4, seed)
        r2 = cycle.kmeans(f.clone(), 3, 4, seed)
        for x, y in zip(r1, r2):
            self.assertTrue(torch.equal(x, y))
        assign, medoid, min_d2 = r1
        self.assertEqual(int(assign[0]), 0)        # the start is sample 0
        for c in range(3):  # each cluster is one of the true groups
            self.assertEqual(len(set(lab[assign == c].tolist())), 1)
            self.assertEqual(int((assign == c).sum()), 100)
            members = torch.nonzero(assign == c)[:, 0]
            self.assertEqual(int(medoid[c]), int(members[torch.argmin(min_d2[members])]))

    def test_balanced_on_mppi_like_samples(self):
        # the planner's features of MPPI samples: no cluster holds more than
        # half of them and each at least 2 %, over several cycles' seeds
        # (clustering the control sequences with a farthest-point start gave
        # W-ref [1017, 1, 1, 1, 1, 1, 1, 1])
        o = cycle.Options()
        for rep in range(4):
            states = mppi_like_states(seed=100 + rep, speed=5.0 + rep)
            f = cycle.kmeans_features(states, sc.VehicleParams().center_offset(), 8)
            assign, medoid, _ = cycle.kmeans(f, 8, o.kmeans_iterations,
                                             cycle.kmeans_seed(o.seed, rep + 1))
            share = torch.bincount(assign, minlength=8).double() / assign.numel()
            self.assertLessEqual(float(share.max()), 0.5, share.tolist())
            self.assertGreaterEqual(float(share.min()), 0.02, share.tolist())
            self.assertTrue(bool((medoid >= 0).all()))
            self.assertTrue(bool((assign[medoid] == torch.arange(8)).all()))

    def test_empty_cluster_medoid(self):
        f = torch.zeros(4, 10)  # all samples equal: clusters beyond the first stay empty
        assign, medoid, _ = cycle.kmeans(f, 3, 2, 123)
        self.assertTrue(bool((assign == 0).all()))
        self.assertEqual(int(medoid[0]), 0)
        self.assertEqual(medoid[1:].tolist(), [-1, -1])


class Tracking(unittest.TestCase):
    def test_lateral_and_speed_terms(self):
        o = cycle.Options()
        route = np.array([[-50.0, 0.0], [200.0, 0.0]])
        path = cycle.build_route(route, np.array([0.0, 1.0]), 4.0, 60.0, 1.0)
        self.assertAlmostEqual(float(path["py"][0]), -1.0, places=5)
        T = 10
        states = torch.zeros(5, T + 1, 1)
        states[0] = torch.arange(T + 1, dtype=torch.float32)[:, None]
        states[1] = 0.5   # 1.5 m left of the route in the origin-shifted frame
        states[3] = 8.0
        z = torch.zeros(T, 1)
        tr, sp, ef, te = cycle.tracking_cost(o, path, states, z, z, 7.0, 0.0, 0.0)
        self.assertAlmostEqual(float(tr[0]), T * o.w_lateral * 1.5 ** 2, places=3)
        self.assertAlmostEqual(float(sp[0]), T * o.w_speed * 1.0, places=4)
        self.assertAlmostEqual(float(ef[0]), 0.0, places=6)
        self.assertAlmostEqual(float(te[0]), o.w_terminal_lateral * 2.25 + o.w_terminal_speed,
                               places=3)


@unittest.skipUnless(os.path.exists(MODEL), "models/garpm.safetensors is missing")
class WholeCycle(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        cls.model = cycle.load_model(MODEL)

    def small(self):
        return cycle.options_for({"samples": 128, "clusters": 3, "rollouts": 4, "max_agents": 2})

    def test_tracks_a_straight_route(self):
        s = sc.straight_scene(speed=6.0, target_speed=8.0, agents=[(-25.0, 3.5, 7.0)])
        s.ego[1], s.ego[2] = 0.8, 0.05   # start off the route and misaligned
        p = cycle.ReferencePlanner(self.small(), model=self.model)
        first = None
        for _ in range(25):
            plan = p.plan(s)
            self.assertTrue(np.isfinite(plan["controls"]).all())
            self.assertTrue(np.isfinite(plan["trajectory"]).all())
            self.assertEqual(plan["trajectory"].shape, (41, 5))
            self.assertEqual(plan["clusters"], 3)
            self.assertEqual(sum(plan["cluster_sizes"]), 128)
            first = first or plan
            sc.advance_workload(s, plan["controls"][0])
        self.assertLess(abs(s.ego[1]), 0.4)           # back near the route (y = 0)
        self.assertLess(abs(s.ego[2]), 0.05)
        self.assertGreater(s.ego[3], 6.8)              # accelerating to the target speed
        self.assertLess(plan["chosen"]["tracking"], first["chosen"]["tracking"])

    def test_risk_sees_an_agent_ahead(self):
        o = self.small()
        ahead = sc.straight_scene(speed=8.0, agents=[(38.0, 0.0, 0.0)])    # stopped, our lane
        clear = sc.straight_scene(speed=8.0, agents=[(45.0, 3.5, 12.0)])   # other lane, away
        runs = {}
        for name, s in (("ahead", ahead), ("clear", clear)):
            p = cycle.ReferencePlanner(o, model=self.model)
            plans = []
            for _ in range(5):
                plans.append(p.plan(s))
                sc.advance_workload(s, plans[-1]["controls"][0])
            runs[name] = plans
        self.assertGreater(float(runs["ahead"][0]["sample_risk"].max()), 100.0)
        self.assertEqual(float(runs["ahead"][0]["sample_risk"].min()), 0.0)
        self.assertLess(max(float(p["sample_risk"].max()) for p in runs["clear"]), 1.0)
        # the plans slow down for the stopped car and keep the target speed otherwise
        self.assertLess(runs["ahead"][-1]["trajectory"][-1, 3], 7.0)
        self.assertGreater(runs["clear"][-1]["trajectory"][-1, 3], 7.8)

    def test_wref_clusters_are_balanced(self):
        # one cycle of W-ref (M = 1024, C = 8): k-means on the box-centre
        # positions spreads the samples (the C++ bench reports a largest
        # share of about 22 %; the old features gave 99 %)
        overrides, s = sc.make_workload("W-ref")
        p = cycle.ReferencePlanner(cycle.options_for(overrides), model=self.model)
        plan = p.plan(s)
        sizes = plan["cluster_sizes"]
        self.assertEqual(len(sizes), 8)
        self.assertEqual(sum(sizes), 1024)
        self.assertLessEqual(max(sizes), 512, sizes)
        self.assertGreater(min(sizes), 0, sizes)
        self.assertTrue(np.isfinite(plan["controls"]).all())


if __name__ == "__main__":
    unittest.main()
