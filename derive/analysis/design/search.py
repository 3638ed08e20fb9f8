"""The search of ``tune``: differential evolution then a pattern search in
every sign region at once, each generation one batched evaluation over the
corners (hardest first, :class:`_Scorer`)."""
import math
import time

import numpy as np

from derive.analysis.loops import loops
from derive.analysis.design import tune_pointing
from derive.analysis.design.tune_box import Objective, _root_stats


class _Scorer:
    """Energies (to minimize) of designs over the box corners, fast and exact
    in what it decides: ``-worst damping`` when every pole of every corner is
    certified stable, else ``1 + max((Re s + bound)/|s|)``.

    Coefficients come from :class:`derive.analysis.loops.loops.CombinedBasis` (one
    matrix product per population); roots from batched companion
    eigenvalues with their a-posteriori error bounds (:mod:`locus`).
    Given a target energy per design (the one it must beat), the corners
    are evaluated in two stages: first the ``hard`` corners (those most
    often the worst so far), then the others only for the designs that
    still can beat their target. The energy over a subset of the corners is
    a lower bound of the energy over all of them (a minimum over fewer
    corners is larger, a maximum smaller), so a design rejected after the
    first stage would have been rejected after all 32: the search takes
    exactly the same steps as with every corner evaluated.
    """

    def __init__(self, sc, box, objective=None):
        P, H, _ = box
        self.objective = objective or Objective()
        self.sc = sc
        self.omega_0 = sc.omega_0
        self.C = P.shape[0]
        self.P, self.H, self.eta = P, H, sc.eta
        ref = lambda v: abs(v) if v != 0 and math.isfinite(v) else 1.0
        # the tilt loop has two inputs (h_dot, eta_dot): its polynomial is not
        # affine in one feedback row, so it is evaluated pair by pair instead
        self.basis = None if self.objective.tilt else loops.CombinedBasis(
            P, H, sc.eta, ref(sc.kp), ref(sc.kd), ref(sc.knut))
        self.designs = 0
        self.corner_evaluations = 0

    def _pairs(self, coeffs, rows, cols, D=None):
        """Root statistics of design ``rows`` at corners ``cols`` (flat pairs):
        from the basis' ``coeffs``, or with the tilt loop from the generated
        ``charpoly_tilt`` at the pairs of ``D`` (rows of 8: the design's 6
        columns, then ``K_tp, K_td``)."""
        if coeffs is None:
            d = D[rows]
            C = loops.tilt_any(self.P[cols], self.H[cols], self.eta, *d.T)
        else:
            C = coeffs[rows, cols]
        z, ok, v, R, _ = _root_stats(C, self.omega_0, self.objective.with_orbit)
        if self.objective.name == "pointing":
            # the non-orbit damping floor and the pitch budget (else infeasible); with
            # the error metric the worst-case pointing error as a "damping" in (0, 1]
            z, ok, v = tune_pointing.constrain(self, D[rows], cols, R, z, ok, v)
        self.corner_evaluations += rows.size
        return z, ok, v

    @staticmethod
    def _energy(z, ok, v):
        return np.where(ok, -z, 1.0 + np.maximum(v, 0.0))

    def describe(self, energy):
        """The best energy as the progress lines show it."""
        if energy > 0:
            return f"{'worst-case damping'} nan"
        if self.objective.error:
            return f"worst-case pointing error {tune_pointing.error_of(-energy, self):.4g} rad"
        return f"worst-case damping {-energy:.4f}"

    def energies(self, designs, network, order, target=None, strict=False):
        """Energies of ``designs`` (N, 6); ``order`` (N, C) gives each
        design's corners, hardest first. Returns ``(energy (N,), full (N,)
        bool, worst corner (N,))``: with a ``target``, designs that cannot
        beat it (``<=``, or ``<`` when ``strict``) keep their first-stage
        lower bound and ``full = False``."""
        D = np.atleast_2d(designs)
        N = D.shape[0]
        self.designs += N
        coeffs = None if self.basis is None else self.basis.coefficients(D, network)
        m = self.C if target is None else min(HARD_CORNERS, self.C)
        rows = np.repeat(np.arange(N), m)
        z, ok, v = self._pairs(coeffs, rows, order[:, :m].ravel(), D)
        z, ok, v = z.reshape(N, m), ok.reshape(N, m), v.reshape(N, m)
        energy = self._energy(z.min(axis=1), ok.all(axis=1), v.max(axis=1))
        full = np.full(N, m == self.C)
        if m < self.C:
            alive = energy < target if strict else energy <= target
            idx = np.nonzero(alive)[0]
            if idx.size:
                r = self.C - m
                rows = np.repeat(idx, r)
                z2, ok2, v2 = self._pairs(coeffs, rows, order[idx, m:].ravel(), D)
                z = np.concatenate([z[idx], z2.reshape(idx.size, r)], axis=1)
                ok = np.concatenate([ok[idx], ok2.reshape(idx.size, r)], axis=1)
                v = np.concatenate([v[idx], v2.reshape(idx.size, r)], axis=1)
                e = self._energy(z.min(axis=1), ok.all(axis=1), v.max(axis=1))
                energy[idx] = e
                full[idx] = True
                cols = np.where(ok.all(axis=1), z.argmin(axis=1), v.argmax(axis=1))
                worst = np.full(N, -1)
                worst[idx] = order[idx][np.arange(idx.size), cols]
                return energy, full, worst
            return energy, full, np.full(N, -1)
        cols = np.where(ok.all(axis=1), z.argmin(axis=1), v.argmax(axis=1))
        return energy, full, order[np.arange(N), cols]


#: Corners of the first stage of :class:`_Scorer` (the hardest so far).
HARD_CORNERS = 4


#: Differential evolution: population per search dimension, crossover
#: probability, range of the (per generation dithered) mutation factor.
POPSIZE, CR, MUTATION = 10, 0.7, (0.5, 1.0)


#: Spread of a population's energies at which its evolution stops.
CONVERGED = 1e-10


class _RegionSearch:
    """State of one region's search (differential evolution, then a
    pattern search), advanced in lockstep with the other regions."""

    def __init__(self, region, sc, budget, seed, starts):
        self.r = region
        self.rng = np.random.default_rng([seed, region.index])
        d = len(region.names)
        self.npop = POPSIZE * d
        de_budget = max(2 * self.npop, (2 * budget) // 3)
        self.gens = max(1, de_budget // self.npop - 1)
        self.budget = budget
        # Latin hypercube initial population, the configured design(s) first
        U = (self.rng.permuted(np.tile(np.arange(self.npop), (d, 1)), axis=1).T
             + self.rng.random((self.npop, d))) / self.npop
        for i, s in enumerate(starts[:self.npop]):
            U[i] = region.encode(s)
        self.U = U
        self.E = None
        self.gen = 0
        self.count = 0
        self.hits = np.zeros(0)
        self.history = []
        self.step = None

    def order(self, n):
        """Corner order for ``n`` designs: most often worst first."""
        o = np.argsort(-self.hits, kind="stable")
        return np.tile(o, (n, 1))

    def note(self, worst):
        w = worst[worst >= 0]
        np.add.at(self.hits, w, 1)

    def trials(self):
        """One generation of best/1/bin trial vectors (SciPy's default
        strategy, with dithering; out-of-box entries redrawn uniformly)."""
        n, d = self.U.shape
        F = self.rng.uniform(*MUTATION)
        best = self.U[np.argmin(self.E)]
        pick = np.argsort(self.rng.random((n, n)) + 2.0 * np.eye(n), axis=1)[:, :2]
        mutant = best + F * (self.U[pick[:, 0]] - self.U[pick[:, 1]])
        cross = self.rng.random((n, d)) < CR
        cross[np.arange(n), self.rng.integers(0, d, n)] = True
        T = np.where(cross, mutant, self.U)
        bad = (T < 0) | (T > 1)
        T[bad] = self.rng.random(np.count_nonzero(bad))
        return T

    def probes(self):
        """Pattern search: +-step along a random orthonormal basis."""
        d = self.U.shape[1]
        Q, _ = np.linalg.qr(self.rng.standard_normal((d, d)))
        T = np.concatenate([self.x + self.step * Q.T, self.x - self.step * Q.T])
        return np.clip(T, 0.0, 1.0)


def _evaluate_batch(scorer, sc, jobs):
    """Evaluate ``jobs`` = [(search, unit rows, targets or None, strict)] in
    as few batched calls as possible (one per law and stage)."""
    out = [None] * len(jobs)
    for network in (True, False):
        idx = [i for i, (s, *_) in enumerate(jobs) if s.r.network == network]
        if not idx:
            continue
        groups = {}
        for i in idx:
            s, U, target, strict = jobs[i]
            groups.setdefault((target is None, strict), []).append(i)
        for (untargeted, strict), ids in groups.items():
            D = np.concatenate([jobs[i][0].r.decode(jobs[i][1], sc) for i in ids])
            order = np.concatenate([jobs[i][0].order(len(jobs[i][1])) for i in ids])
            target = None if untargeted else np.concatenate([jobs[i][2] for i in ids])
            e, full, worst = scorer.energies(D, network, order, target, strict)
            at = 0
            for i in ids:
                n = len(jobs[i][1])
                jobs[i][0].count += n
                jobs[i][0].note(worst[at:at + n])
                out[i] = (e[at:at + n], full[at:at + n])
                at += n
    return out


def _search_regions(sc, box, regs, budget, seed, starts, say, t0, objective=None):
    """Differential evolution and a pattern-search polish of every region,
    all regions advanced together so that each generation is one batch."""
    scorer = _Scorer(sc, box, objective)
    S = [_RegionSearch(r, sc, budget, seed, starts.get(r.name, [])) for r in regs]
    for s in S:
        s.hits = np.zeros(scorer.C)
    for s, (e, _) in zip(S, _evaluate_batch(scorer, sc, [(s, s.U, None, False) for s in S])):
        s.E = e
    G = max(s.gens for s in S)
    say(f"tune: {scorer.C} corners, {len(S)} sign regions ({', '.join(s.r.name for s in S)}); "
        f"differential evolution up to {G} generations, then a pattern search")
    for g in range(1, G + 1):
        act = [s for s in S if s.gen < s.gens]
        if not act:
            break
        jobs = [(s, s.trials(), s.E, False) for s in act]
        for (s, T, _, _), (e, _) in zip(jobs, _evaluate_batch(scorer, sc, jobs)):
            win = e <= s.E
            s.U[win], s.E[win] = T[win], e[win]
            s.gen += 1
            s.history.append(float(s.E.min()))
            if np.ptp(s.E) <= CONVERGED:      # population collapsed: go on to the polish
                s.gens = s.gen
        if g % 10 == 0 or g == G:
            best = min(float(s.E.min()) for s in S)
            say(f"  generation {g:4d}/{G}: best {scorer.describe(best)}  ({scorer.designs} designs, "
                f"{scorer.corner_evaluations} corner evaluations, "
                f"{time.perf_counter() - t0:.1f} s)")
    for s in S:
        i = int(np.argmin(s.E))
        s.x, s.e, s.step = s.U[i].copy(), float(s.E[i]), 0.05
    say(f"  pattern search polish (up to {budget} designs per region in all)")
    while True:
        act = [s for s in S if s.step > 1e-9 and s.count + 2 * len(s.x) <= s.budget]
        if not act:
            break
        jobs = [(s, s.probes(), np.full(2 * len(s.x), s.e), True) for s in act]
        for (s, T, _, _), (e, full) in zip(jobs, _evaluate_batch(scorer, sc, jobs)):
            j = int(np.argmin(np.where(full, e, np.inf)))
            if full[j] and e[j] < s.e:
                s.x, s.e = T[j], float(e[j])
                s.step = min(2.0 * s.step, 0.25)
            else:
                s.step *= 0.5
    return S, scorer
