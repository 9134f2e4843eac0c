"""Profiles of the sessions fits' parameters at a bound (issue 52: "every fitted parameter at a bound is listed with
its profile and its source"), and the fits polished by them.

A parameter a fit leaves at a bound is pinned at points :data:`POINTS` of its prior standard deviation inward from
that bound, and every other unknown of the hypothesis is refitted there (the fit's own Gauss-Newton,
:func:`testbed.identify.sessions_solver.solve`, from the answer). The profile is the rise of the whole objective (the
entries' and every prior's half squared normalized residual, the pinned parameter's prior included) over the
answer's. A rise above :data:`COST_90` at one standard deviation says the bound holds the answer back: the data and
priors want the parameter beyond it, a finding about the model (its family cannot reach the fit's optimum); a rise
below it says the answer does not rest on the bound (the likelihood-ratio test of one unknown at 90 % cannot tell
the bound from a point a standard deviation inside it). A point *below* the answer says the answer is not a minimum
(the objective is not convex: a step of half a standard deviation can reach another basin, which the fit's local
steps do not): :func:`polish` then refits every unknown from there.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from testbed.identify.sessions_solver import Space, at_bound, entries_at, jacobian, objective, solve
from testbed.identify.stage2 import COST_90

POINTS = (0.5, 1.0)  # prior standard deviations inward from the bound at which a profile refits the rest
ROUNDS = 3  # free refits from a profile's lower point, at most, per fit
LOWER = 0.05  # a profile point this far below the answer's objective says the answer is not a minimum (a twentieth
# of a unit: far below COST_90, above the fit's own rounding of its objective, recomputed equal to 1e-6)


def reduced(sp: Space, i: int) -> Space:
    """``sp`` without its ``i``-th unknown."""
    keep = [j for j in range(sp.k) if j != i]
    return replace(sp, names=[sp.names[j] for j in keep], mu=sp.mu[keep], sigma=sp.sigma[keep], lo=sp.lo[keep],
                   hi=sp.hi[keep], moves=[sp.moves[j] for j in keep], steps=sp.steps[keep], trust=sp.trust[keep])


class Pinned:
    """Runs of a reduced space: each candidate gets the pinned unknown ``i`` back at ``value`` and runs in the
    full space ``sp``."""

    def __init__(self, runs: Callable, sp: Space, i: int, value: float) -> None:
        self.runs, self.sp, self.i, self.value = runs, sp, i, value

    def full(self, x: np.ndarray) -> np.ndarray:
        """The full space's unknowns (k,) of a reduced candidate (k - 1,)."""
        return np.insert(x, self.i, self.value)

    @property
    def count(self) -> int:
        """Runs made so far (the underlying runner's count)."""
        return getattr(self.runs, "count", 0)

    def __call__(self, batch: Sequence[tuple[np.ndarray, Space, str]]) -> np.ndarray:
        return self.runs([(self.full(x), self.sp, c) for x, _, c in batch])


def profile(runs: Callable, sp: Space, x: np.ndarray, target: dict[str, np.ndarray], name: str,
            points: Sequence[float] = POINTS, base: tuple[dict, dict] | None = None,
            progress: Callable[[str], None] = print, label: str = "") -> dict[str, Any]:
    """The profile of the unknown ``name`` of ``sp`` from the answer ``x`` at a bound: at each of ``points``
    (prior standard deviations inward, clipped to the other bound) the others refitted on ``target``'s rows.
    ``base``: the entries and Jacobian at ``x`` (the Jacobian, less the pinned column, starts each refit)."""
    i = sp.names.index(name)
    at_lo = x[i] <= sp.lo[i] + 1e-6
    if not at_lo and x[i] < sp.hi[i] - 1e-6:
        raise ValueError(f"{name} = {x[i]:.6g} is at neither of its bounds [{sp.lo[i]:.6g}, {sp.hi[i]:.6g}]")
    fitted = list(target)
    y_best, J_best = base if base is not None else (None, None)
    if y_best is None:
        y_best = entries_at(runs, x, sp, fitted)
    if J_best is None:
        J_best = jacobian(runs, x, sp, fitted, y_best)
    obj0, chi0 = objective(y_best, target, x, sp)
    sub = reduced(sp, i)
    out = []
    for m in points:
        v = float(np.clip(x[i] + (m if at_lo else -m) * sp.sigma[i], sp.lo[i], sp.hi[i]))
        pin = Pinned(runs, sp, i, v)
        x0 = np.delete(x, i)
        y0 = entries_at(pin, x0, sub, fitted)
        J0 = {c: np.delete(J_best[c], i, axis=1) for c in fitted}
        r = solve(pin, x0, sub, target, (), y0, J0, progress, f"{label}{name} at {m:g} sd")
        xf = pin.full(r["x"])
        obj, chi = objective(r["y"], target, xf, sp)
        others = np.delete((xf - x) / sp.sigma, i)
        at = [nm for nm in at_bound(sp, xf) if nm != name]
        out.append({"sd": m, "value": v, "objective": obj, "chi2": chi, "d_objective": obj - obj0,
                    "d_chi2": chi - chi0, "converged": r["converged"], "steps": r["steps"],
                    "jacobians": r["jacobians"], "largest_move_sd": float(np.abs(others).max()),
                    "largest_move": sub.names[int(np.abs(others).argmax())], "at_bound": at, "x": xf})
    rise = out[-1]["d_objective"]
    if min(q["d_objective"] for q in out) < -LOWER:
        verdict = "not a minimum: a point inside is lower"
    else:
        verdict = "held by the bound" if rise > COST_90 else "not resting on the bound"
    return {"name": name, "side": "lo" if at_lo else "hi", "value": float(x[i]),
            "bound": float(sp.lo[i] if at_lo else sp.hi[i]), "sigma": float(sp.sigma[i]),
            "objective": obj0, "chi2": chi0, "points": out, "verdict": verdict}


def polish(runs: Callable, sp: Space, best: dict[str, Any], target: dict[str, np.ndarray],
           progress: Callable[[str], None] = print, label: str = "", rounds: int = ROUNDS,
           predict: Sequence[str] = ()) -> tuple[dict[str, Any], list[dict[str, Any]], list[dict[str, Any]]]:
    """A fit's answer ``best`` (:func:`testbed.identify.sessions_solver.solve`'s) checked by the profiles of its
    unknowns at a bound: where a profile's point lies more than :data:`LOWER` below it, a refit with every unknown
    free from the lowest such point replaces it and is profiled again, at most ``rounds`` times. Returns the answer,
    its profiles and the refits (each a start, with its ``origin``). ``predict``: the controllers the fit predicts
    without fitting them (the validation's ATV row), computed at each refit's answer as at the starts'."""
    restarts: list[dict[str, Any]] = []
    fitted = list(target)
    for k in range(rounds + 1):
        at = at_bound(sp, best["x"])
        if not at:
            return best, [], restarts
        y = {c: best["y"][c] for c in fitted}
        J = jacobian(runs, best["x"], sp, fitted, y)
        prof = [profile(runs, sp, best["x"], target, nm, POINTS, (y, J), progress, f"{label}: ") for nm in at]
        points = [(q, p["name"]) for p in prof for q in p["points"]]
        q, name = min(points, key=lambda t: t[0]["objective"])
        if q["objective"] >= best["objective"] - LOWER or k == rounds:
            return best, prof, restarts
        progress(f"  sessions {label}: {name} at {q['sd']:g} sd lies {-q['d_objective']:.2f} below the answer; "
                 "a free refit from there")
        r = solve(runs, np.asarray(q["x"]), sp, target, predict, None, None, progress, f"{label}, free from {name}")
        r["origin"] = f"the profile of {name} at {q['sd']:g} sd"
        restarts.append(r)
        if r["objective"] < best["objective"]:
            best = r
    return best, prof, restarts


def render(hypotheses: dict[str, dict[str, Any]], points: Sequence[float], cost_90: float = COST_90,
           title: str = "Profiles of the unknowns at a bound") -> str:
    """A table of each hypothesis's unknowns at a bound (``hypotheses[h]["profiles"]``): its bound, the objective's
    rise at each point inward and the verdict; then the bounds' sources. ``title``: whose profiles they are."""
    lines = [f"{title}: each pinned {', '.join(f'{p:g}' for p in points)} prior sd "
             "inward, the rest refitted; the objective's rise over the answer's (held by the bound where the rise at "
             f"{points[-1]:g} sd exceeds {cost_90:.2f}, chi2(1)'s 90 % over 2)",
             "| hypothesis | unknown | bound | " + " | ".join(f"rise at {p:g} sd (data chi2)" for p in points)
             + " | refits converged | largest other move (sd) | verdict |",
             "|---|---|---|" + "---|" * len(points) + "---|---|---|"]
    sources: dict[str, str] = {}
    for h, e in hypotheses.items():
        for p in e.get("profiles", []):
            rises = " | ".join(f"{q['d_objective']:+.2f} ({q['d_chi2']:+.2f})" for q in p["points"])
            ok = sum(q["converged"] for q in p["points"])
            conv = "all" if ok == len(p["points"]) else f"{ok} of {len(p['points'])}"
            move = max(p["points"], key=lambda q: q["largest_move_sd"])
            lines.append(f"| {h} | {p['name']} | {p['side']} {p['bound']:.4g} | {rises} | {conv} "
                         f"| {move['largest_move']} {move['largest_move_sd']:.2f} | {p['verdict']} |")
            key = p["name"] if p["name"].startswith("spring") else p["name"].rstrip("0123456789")
            sources.setdefault(key, p["source"])
    lines += ["", "bounds' sources:"] + [f"- {k}: {v}" for k, v in sources.items()]
    return "\n".join(lines)
