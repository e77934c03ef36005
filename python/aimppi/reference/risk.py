"""The reference cycle's collision risk: the exact disk probability of a
Gaussian (Marcum Q by Gauss-Legendre quadrature), its table, the ego's circle
cover and the mixture risk (kernels/scalar_disk.cpp, scalar_risk.cpp; used
by cycle.py)."""
import math

import numpy as np
import torch

_GL_NODES = 20
_HALF_WIDTH = 6.5


def _gauss_legendre(n):
    return (torch.tensor(z, dtype=torch.float64) for z in np.polynomial.legendre.leggauss(n))


def disk_probability(a, b, dtype=torch.float32, nodes=_GL_NODES):
    """P(|X| <= b) for X ~ N(mu, I_2), |mu| = a (both in units of sigma):
    1 - Q1(a, b) = int_0^b x exp(-(x-a)^2/2) i0e(a x) dx, by 20-point
    Gauss-Legendre over [0, b] cut to a -+ 6.5 (the C++ kernel's rule; i0e is
    torch.special.i0e instead of the C++ Chebyshev fit). Pairs with
    a >= b + 6.5 are 0 and skip the quadrature. b: a float or broadcastable."""
    a = a.abs()
    b = torch.as_tensor(b, dtype=a.dtype).expand_as(a)
    out = torch.zeros_like(a)
    near = (a < b + _HALF_WIDTH) & (b > 0)
    if not near.any():
        return out
    an, bn = a[near].to(dtype), b[near].to(dtype)
    lo = torch.maximum(-an, torch.full_like(an, -_HALF_WIDTH))
    hi = torch.minimum(bn - an, torch.full_like(an, _HALF_WIDTH))
    half, mid = 0.5 * (hi - lo), 0.5 * (hi + lo)
    gl_x, gl_w = _gauss_legendre(nodes)
    u = mid[:, None] + half[:, None] * gl_x.to(dtype)     # [N, nodes]
    x = an[:, None] + u
    f = x * torch.exp(-0.5 * u * u) * torch.special.i0e(an[:, None] * x)
    p = (half * (f * gl_w.to(dtype)).sum(1)).clamp(0.0, 1.0)
    out[near] = torch.where(hi > lo, p, torch.zeros_like(p)).to(out.dtype)
    return out


class DiskTable:
    """1 - Q1(a, b) for the planner's fixed b = R/sigma as a function of a alone,
    tabulated once at setup on [0, b + 6.5] (8193 points, float64 quadrature
    with 64 Gauss-Legendre nodes) and linearly interpolated; 0 beyond. Against
    scipy's non-central chi-square CDF the interpolated values are within
    about 1e-7 (tests/test_reference_cycle.py checks < 1e-6)."""

    def __init__(self, b, points=8193):
        self.b = float(b)
        self.a_max = self.b + _HALF_WIDTH
        a = torch.linspace(0.0, self.a_max, points, dtype=torch.float64)
        p = disk_probability(a, self.b, dtype=torch.float64, nodes=64)
        self.inv_h = (points - 1) / self.a_max
        self.p = p.float()
        self.dp = torch.cat([p[1:] - p[:-1], torch.zeros(1, dtype=torch.float64)]).float()
        self.last = points - 1

    def __call__(self, a):
        u = (a * self.inv_h).clamp_(max=self.last)   # a beyond the table -> its last entry, 0
        i = u.long()
        return torch.take(self.dp, i).mul_(u.sub_(i)).add_(torch.take(self.p, i))


def circle_cover(n, length, width, rear):
    """`n` equal circles covering a box along its length: offsets from the
    reference point, and the radius (half the diagonal of one slice)."""
    slice_ = length / n
    return [-rear + slice_ * (c + 0.5) for c in range(n)], 0.5 * math.hypot(slice_, width)


def mixture_weights(loglik):
    """Per-step mixture weights from log-likelihoods [..., B, K]: softmax over
    the rollouts b of the running sum up to token t (uniform when no rollout
    has a finite sum, like the C++)."""
    run = torch.cumsum(loglik, -1)
    top = run.max(-2, keepdim=True).values
    e = torch.where(torch.isfinite(top), torch.exp(run - top), torch.ones_like(run))
    return e / e.sum(-2, keepdim=True)


def joint_probability(ego, agents, weights, geom):
    """Joint collision probability of ego poses against mixtures.

    ego [n, T, 3] rear-axle (x, y, heading); agents [A, B, T, 3] box centres of
    the B rollouts; weights [A, B, T] mixture weights per 0.1 s step.
    Returns P_joint [n, T] = 1 - prod_a (1 - sum_b w_b (1 - Q1(d_ab/sigma, R/sigma)))
    with d the least distance between an ego and an agent circle centre."""
    eo, ao, R, sigma = geom["ego_offsets"], geom["agent_offsets"], geom["radius"], geom["sigma"]
    ec, es = torch.cos(ego[..., 2]), torch.sin(ego[..., 2])          # [n, T]
    ac, as_ = torch.cos(agents[..., 2]), torch.sin(agents[..., 2])  # [A, B, T]
    # Broadcast to [n, T, A, B].
    ax = agents[..., 0].permute(2, 0, 1)[None]
    ay = agents[..., 1].permute(2, 0, 1)[None]
    ac, as_ = ac.permute(2, 0, 1)[None], as_.permute(2, 0, 1)[None]
    exy = [(ego[..., 0] + e * ec)[..., None, None] for e in eo]
    eyy = [(ego[..., 1] + e * es)[..., None, None] for e in eo]
    d2, dd, tmp = None, None, None
    for c in ao:
        cx, cy = ax + c * ac, ay + c * as_
        for ex, ey in zip(exy, eyy):
            # (cx - ex)^2 + (cy - ey)^2 with in-place ops (fewer big temporaries)
            dd = torch.sub(cx, ex, out=dd).square_()
            tmp = torch.sub(cy, ey, out=tmp).square_()
            dd.add_(tmp)
            if d2 is None:
                d2, dd = dd, None
            else:
                torch.minimum(d2, dd, out=d2)
    disk = geom.get("disk")
    a = d2.sqrt_().mul_(1.0 / sigma)
    p = disk(a) if disk is not None else disk_probability(a, R / sigma)   # [n, T, A, B]
    pa = p.mul_(weights.permute(2, 0, 1)[None]).sum(-1).clamp(max=1.0)  # [n, T, A]
    return 1.0 - torch.prod(1.0 - pa, -1)


def risk_cost(pj, o):
    return (o.w_soft * pj + o.w_hard * (pj > o.threshold).float()).sum(-1)
