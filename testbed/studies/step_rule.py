"""The physics step's accuracy rule: every RMS axis of every built-in controller within 1 % of a reference run.

The plant's integrator and step live in the model file (``<option integrator=... timestep=...>``). The rule
(models/m16ib/README.md): on the default study (plan, reference, plant), each built-in controller's nine RMS
axes with the model's step lie within :data:`RULE` (relative) of the same run with RK4 at
:data:`REFERENCE_STEP`. 1 % is far below what separates the controllers (their ratios to PID differ by
tens of percent) and below the model's identified uncertainty.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import controllers
from testbed.procs import pool

RULE = 0.01  # the largest relative change of any RMS axis
REFERENCE_STEP = 1e-4  # s, RK4
BUILTIN = tuple(controllers.BUILTIN)  # every built-in controller, the registry's (one list of them)
INTEGRATORS = {"Euler": 0, "RK4": 1, "implicit": 2, "implicitfast": 3}


def _rms(model: str | None, name: str, integrator: str | None, timestep: float | None, seed: int) -> np.ndarray:
    import mujoco

    from testbed import metrics
    from testbed.defaults import default_plant
    from testbed.experiment import Experiment, realize, simulate_on, synthesize_on

    st = realize(Experiment(robot=model))
    plant = default_plant(st.robot, seed)
    if integrator is not None:
        plant.model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    if timestep is not None:
        plant.model.opt.timestep = timestep
    ctl = synthesize_on(name, st.robot, st.reference)
    try:
        run = simulate_on(plant, ctl, st.reference)
    except Exception:  # noqa: BLE001 - a step that diverges fails the rule
        return np.full(9, np.nan)
    r = metrics.rms(run)
    return np.concatenate([r["rms_theta"], r["rms_xyz"]])


def _task(args: tuple) -> np.ndarray:
    return _rms(*args)


def check_steps(candidates: list[tuple[str | None, float | None]], model: str | None = None,
                names: tuple[str, ...] = BUILTIN, seed: int = 0, jobs: int = 2) -> list[dict[str, Any]]:
    """Measure the rule for each ``(integrator, timestep)`` candidate (None: the model's), against one set of
    reference runs.

    Returns
    -------
    list of dict
        Per candidate: ``change`` (controller -> largest relative change of its nine RMS axes; inf where the
        run diverged), ``largest``, ``passes`` (``largest <= RULE``), the step tried and the reference's.
    """
    from testbed.defaults import robot_of

    m = robot_of(model).mj_model
    tasks = [(model, n, "RK4", REFERENCE_STEP, seed) for n in names]
    for integrator, timestep in candidates:
        tasks += [(model, n, integrator, timestep, seed) for n in names]
    with pool(max(1, jobs)) as ex:
        res = list(ex.map(_task, tasks))
    ref = res[: len(names)]
    out = []
    for c, (integrator, timestep) in enumerate(candidates):
        got = res[len(names) * (c + 1): len(names) * (c + 2)]
        change = {}
        for n, g, r in zip(names, got, ref):
            if not (np.all(np.isfinite(g)) and np.all(np.isfinite(r))):
                change[n] = float("inf")
                continue
            # an axis the robot does not move (a planar arm's z) has an RMS of 0 in both runs: no change; the
            # others relative to themselves, floored at a millionth of their group's largest (joints, TCP)
            nj = len(r) - 3
            floor = np.r_[np.full(nj, 1e-6 * np.abs(r[:nj]).max()), np.full(3, 1e-6 * np.abs(r[nj:]).max())]
            scale = np.maximum(np.abs(r), floor)
            rel = np.where(scale > 0, np.abs(g - r) / np.where(scale > 0, scale, 1.0), 0.0)
            change[n] = float(np.max(rel))
        largest = max(change.values())
        used_int = integrator or next(k for k, v in INTEGRATORS.items() if v == int(m.opt.integrator))
        out.append({"integrator": used_int, "timestep": float(timestep or m.opt.timestep),
                    "reference": {"integrator": "RK4", "timestep": REFERENCE_STEP}, "rule": RULE, "change": change,
                    "largest": largest, "passes": bool(largest <= RULE)})
    return out


def check_step(model: str | None = None, integrator: str | None = None, timestep: float | None = None,
               names: tuple[str, ...] = BUILTIN, seed: int = 0, jobs: int = 2) -> dict[str, Any]:
    """The rule for one step: the model's, or ``integrator`` and ``timestep`` (s) in its place
    (:func:`check_steps`)."""
    return check_steps([(integrator, timestep)], model, names, seed, jobs)[0]
