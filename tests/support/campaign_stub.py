"""A stand-in for one run of a campaign that keeps the interface of
:mod:`derive.campaign.runs` exactly (``run_one(flight, campaign, sc, i,
history)`` -> ``(row, hist)``, the same OUTCOMES and HISTORY, run i drawing
from ``SeedSequence(seed, spawn_key=(i,))``): a damped oscillator per
angle, cheap, so that the engine's tests exercise the engine alone."""
from dataclasses import dataclass

import numpy as np

OUTCOMES = ("psi_std", "phi_std", "theta_std", "psi_peak", "phi_peak", "theta_peak",
            "psi_end", "phi_end", "theta_end", "hdot_peak", "saturated_fraction", "code")
HISTORY = ("t", "psi", "phi", "theta")


@dataclass(frozen=True)
class Campaign:
    runs: int
    seed: int
    duration: float = 200.0
    settle: float = 50.0
    dispersions: tuple = ("h", "phi0")
    noise: tuple = ()
    source: str = "stub"
    fail_every: int = 0            # a run i with i % fail_every == fail_every - 1 fails

    def columns(self):
        return tuple(self.dispersions)

    def fingerprint(self, sc):
        import hashlib
        return hashlib.sha256(repr((self, sc)).encode()).hexdigest()


class Flight:
    @classmethod
    def build(cls, sc, campaign):
        return cls()


def run_one(flight, campaign, sc, i, history=False):
    rng = np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=(i,)))
    h = 1.0 + 0.05 * rng.standard_normal()
    phi0 = 1e-3 * rng.standard_normal()
    dt = 0.5
    t = np.arange(0.0, campaign.duration + dt / 2, dt)
    w = 0.05 * h
    noise = 1e-5 * rng.standard_normal((3, t.size))
    ang = np.array([phi0 * np.exp(-0.01 * t) * np.cos(w * t + k) for k in range(3)]) + noise
    sel = t >= campaign.settle
    code = -3 if campaign.fail_every and i % campaign.fail_every == campaign.fail_every - 1 else 0
    row = {"run": i, "h": float(h), "phi0": float(phi0)}
    for k, a in enumerate(("psi", "phi", "theta")):
        row[f"{a}_std"] = float(np.std(ang[k, sel]))
        row[f"{a}_peak"] = float(np.max(np.abs(ang[k, sel])))
        row[f"{a}_end"] = float(ang[k, -1])
    row["hdot_peak"] = float(abs(h * phi0))
    row["saturated_fraction"] = 0.0
    row["code"] = code
    hist = None
    if history:
        hist = {"t": t, "psi": ang[0], "phi": ang[1], "theta": ang[2]}
    return row, hist


def job(runs=40, seed=3, **kw):
    from derive.campaign import engine
    c = Campaign(runs, seed, **kw)
    return engine.Job("sc", c, Flight.build("sc", c), run_one, OUTCOMES)
