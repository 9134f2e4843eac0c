"""The one runner: a controller synthesized on an experiment's set-up and run on its plant, with a typed result.

Every study, the campaign's workers and the scenarios synthesize through :func:`synthesize_on` and run through
:func:`simulate_on` (the only callers of ``controllers.make`` and ``sim.run`` in the product code, a layout test
holds it); :func:`run_controller` is both on a :class:`~testbed.defaults.Setup`, with the synthesis cache, and
:func:`run_all` every controller of an experiment, on worker processes forked after the plan where ``jobs`` > 1
(results identical to the serial run: every step is deterministic).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import controllers
from testbed import metrics, sim
from testbed.cache import Cache, controller_from, controller_state, digest
from testbed.config import require_array
from testbed.defaults import Setup, default_plant, log
from testbed.errors import TestbedError
from testbed.experiment.value import Experiment
from testbed.procs import pool

DEGRADED_SHARE = 0.05  # a scheduled controller on its PD fallback for more than this share of the ticks is not itself


def synthesize_on(name: str, robot: Any, reference: Any, **options: Any) -> Any:
    """Controller ``name`` synthesized on ``robot`` for ``reference`` with config fields ``options``
    (``controllers.make``)."""
    return controllers.make(name, robot, reference, **options)


def simulate_on(plant: Any, ctl: Any, reference: Any, progress: bool = False) -> sim.Run:
    """The closed loop of ``ctl`` on ``plant`` along ``reference`` (``sim.run``, which resets the controller)."""
    return sim.run(plant, ctl, reference, progress=progress)


def synthesize(st: Setup, name: str, options: dict[str, Any] | None = None, cache: Cache | None = None) -> Any:
    """Controller ``name`` on ``st``; with ``cache`` (whose ``setup_key`` names ``st``), a built-in controller's
    synthesis is taken from it when its inputs are the same, and stored there otherwise; ``cache.said[name]``
    records which."""
    key = None
    if cache is not None and name in controllers.BUILTIN and cache.setup_key is not None:
        key = digest("synthesis", cache.setup_key, name, options or {})
        state = cache.get("synthesis", key)
        if state is not None:
            cache.said[name] = "reused"
            log(f"cache: {name}'s synthesis reused ({cache.folder})")
            return controller_from(state, st.robot, st.reference)
    ctl = synthesize_on(name, st.robot, st.reference, **(options or {}))
    if key is not None:
        cache.put("synthesis", key, controller_state(ctl))
        cache.said[name] = "computed"
    elif cache is not None:
        cache.said[name] = "not cached (a user's controller: its code is not in the key)"
    return ctl


def run_controller(st: Setup, name: str, seed: int, options: dict[str, Any] | None = None,
                   plant: dict[str, Any] | None = None, progress: bool = False,
                   cache: Cache | None = None) -> tuple[Any, sim.Run]:
    """Synthesize controller ``name`` on ``st`` (:func:`synthesize`) and run it on the default plant of ``seed``
    (``plant``: PlantConfig fields over the default). Returns the controller and its run."""
    from testbed.progress import phase

    with phase(f"synthesis or its cache read: {name}"):
        ctl = synthesize(st, name, options, cache)
    with phase(f"run: {name}"):
        return ctl, simulate_on(default_plant(st.robot, seed, **(plant or {})), ctl, st.reference, progress)


def gain_info(ctl: Any) -> dict[str, Any]:
    """Gain storage, sigma_max ranges and per-joint diagonal ratios to PID's K_P, K_V (eq. 5.27
    comparability, and the diagonal comparison it hides), from the controller's ``gains()``; empty
    for a controller that reports none."""
    from testbed.errors import ConfigError, TestbedError, user_code_error

    robot = getattr(ctl, "robot", None)
    K_P, K_V = (robot.defaults.K_P, robot.defaults.K_V) if robot is not None else ((), ())
    name = getattr(ctl, "name", type(ctl).__name__)
    try:
        pos, vel = ctl.gains()
    except NotImplementedError:  # the base class's: a controller without gain matrices
        return {}
    except TestbedError:
        raise
    except Exception as exc:  # a user's gains() that raises: one line naming it, as its __call__'s
        raise user_code_error(f"controller {name!r}", "gains()", exc) from exc
    pos, vel = np.asarray(pos, dtype=float), np.asarray(vel, dtype=float)
    n_j = len(K_P) if robot is None else robot.n
    for what, g in (("position", pos), ("speed", vel)):
        require_array(g, f"controller {name!r}: gains() returned {what} gains that", shape=(None, n_j, n_j))
        if len(g) < 1:
            raise ConfigError(f"controller {name!r}: gains() returned no {what} gains")
    sp = np.linalg.svd(pos, compute_uv=False)[:, 0]
    sv = np.linalg.svd(vel, compute_uv=False)[:, 0]
    n = pos.shape[-1]
    out: dict[str, Any] = {
        "gain_matrices": 2 * len(pos),
        "sigma_max_pos": [float(sp.min()), float(sp.max())], "sigma_max_vel": [float(sv.min()), float(sv.max())],
    }
    if n == len(K_P):
        out["diag_ratio_pos"] = (np.median(np.diagonal(pos, axis1=1, axis2=2), axis=0) / np.array(K_P)).tolist()
        out["diag_ratio_vel"] = (np.median(np.diagonal(vel, axis1=1, axis2=2), axis=0) / np.array(K_V)).tolist()
    rep = getattr(ctl, "report", None)
    if rep is not None and rep.regions is not None:
        out["L"] = int(rep.regions)
    if hasattr(ctl, "H"):
        out["H"] = int(ctl.H)
    return out


# ---- the typed result ----------------------------------------------------------------------------------------
def outputs(n: int) -> list[str]:
    """The output columns of a run on an ``n``-joint robot (:meth:`RunResult.row`)."""
    return ([f"rms_theta_{i}" for i in range(1, n + 1)] + ["rms_x", "rms_y", "rms_z"]
            + [f"u_peak_ratio_{i}" for i in range(1, n + 1)] + ["acc_overshoot", "saturated_any_ticks", "wall_s"])


def units(n: int) -> dict[str, str]:
    """The outputs' units (rms_theta: motor side; rms_x/y/z: TCP, metres, as stored)."""
    return {**{f"rms_theta_{i}": "rad" for i in range(1, n + 1)}, "rms_x": "m", "rms_y": "m", "rms_z": "m",
            **{f"u_peak_ratio_{i}": "1" for i in range(1, n + 1)}, "acc_overshoot": "m/s^2",
            "saturated_any_ticks": "ticks", "wall_s": "s"}


def row_of(robot: Any, run: sim.Run) -> dict[str, float]:
    """A run's row outputs (:func:`outputs`, but ``wall_s``): RMS per joint (motor side, rad) and TCP axis (m),
    peak torque over the limit per joint, the accelerometer's overshoot, and the trajectory's ticks with any
    joint saturated (``saturated_any_ticks``; the summary's ``saturated_ticks`` counts per joint over the run)."""
    r = metrics.rms(run)
    out = {f"rms_theta_{i + 1}": float(v) for i, v in enumerate(r["rms_theta"])}
    out.update({f"rms_{a}": float(v) for a, v in zip("xyz", r["rms_xyz"])})
    out.update({f"u_peak_ratio_{i + 1}": float(v) for i, v in enumerate(metrics.u_peak_ratio(run))})
    out["acc_overshoot"] = float(metrics.accelerometer_metrics(robot, run)["acc_overshoot"])
    out["saturated_any_ticks"] = float(np.any(run.sat[: run.H], axis=1).sum())
    return out


@dataclass
class RunResult:
    """One controller's run on an experiment: what the tables and the JSON report (``summary``: the metrics of
    :func:`testbed.metrics.summary`, the gains' comparability, a scheduled controller's region use) and the
    run itself (``run``, for the recording; None where it stayed in a worker).

    :meth:`to_json` is the compare JSON's per-controller object, :meth:`row` the campaign row's outputs."""

    controller: str
    summary: dict[str, Any]
    run: sim.Run | None = field(default=None, repr=False)

    @classmethod
    def of(cls, st: Setup, ctl: Any, run: sim.Run, name: str) -> RunResult:
        """The result of ``ctl``'s ``run`` on ``st``."""
        res = metrics.summary(st.robot, run)
        res.update(gain_info(ctl))
        if "fallback" in run.diagnostics:  # a scheduled controller: how the regions were used
            H = run.H
            res["fallback_fraction"] = float(run.diagnostics["fallback"][:H].mean())
            res["degraded"] = bool(res["fallback_fraction"] > DEGRADED_SHARE)
            region = run.diagnostics["region"][:H]
            res["regions_visited"] = int(len(np.unique(region[region >= 0])))
        return cls(name, res, run)

    def to_json(self) -> dict[str, Any]:
        """The per-controller object of ``testbed compare --json``."""
        return self.summary

    def row(self, robot: Any) -> dict[str, float]:
        """The campaign row's outputs of this run on ``robot`` (:func:`row_of`; computed when asked: a comparison
        reports :attr:`summary` alone)."""
        if self.run is None:
            raise TestbedError(f"{self.controller}: the run stayed in its worker; no row can be made of the summary")
        return row_of(robot, self.run)


_ADOPTED: list[tuple[Setup, Experiment, Cache | None]] = []  # a worker process's job; the parent never sets it


def _adopt(job: tuple[Setup, Experiment, Cache | None]) -> None:
    """A forked worker's initializer: the job it serves, inherited through the fork (a fork context pickles no
    initializer argument), kept in the worker's own memory."""
    _ADOPTED[:] = [job]


def _worker(name: str) -> tuple[RunResult, str, list[tuple[str, str, bytes]]]:
    st, exp, cache = _ADOPTED[0]
    kept = 0 if cache is None else len(cache.pending)  # the entries the parent kept before the fork are its own
    ctl, run = run_controller(st, name, exp.seed, exp.options_of(name), exp.plant_fields, cache=cache)
    res = RunResult.of(st, ctl, run, name)
    run.reference = None  # the parent has it (1.7 MB of the 4.5 MB a result pickles to): it puts it back
    if cache is None:
        return res, "", []
    new, cache.pending = cache.pending[kept:], cache.pending[:kept]
    return res, cache.said[name], new  # the parent writes the entries when the study is done


def run_all(st: Setup, exp: Experiment, jobs: int = 1, cache: Cache | None = None,
            on_result: Callable[[str, RunResult], object] | None = None,
            on_start: Callable[[], object] | None = None) -> dict[str, RunResult]:
    """Every controller of ``exp`` on the same set-up ``st``, in its order (``cache``: see :func:`synthesize`).

    ``on_result(name, result)``: called with each result as it arrives, in that order (with ``jobs > 1`` while the
    workers run the later ones: the parent's own work, a recording, overlaps theirs). ``on_start()``: called once
    before the first result, with ``jobs > 1`` once the workers have been forked (the parent's own preparation, a
    recording's imports, then overlaps the first runs instead of delaying the last)."""
    import multiprocessing as mp

    names = list(exp.controllers)
    results: dict[str, RunResult] = {}
    if jobs > 1 and len(names) > 1 and "fork" in mp.get_all_start_methods():
        log(f"synthesizing and running {', '.join(names)} on {min(jobs, len(names))} processes ...")
        with pool(min(jobs, len(names)), mp_context=mp.get_context("fork"), initializer=_adopt,
                  initargs=((st, exp, cache),)) as ex:
            done = ex.map(_worker, names)  # the workers forked here, before the parent imports anything more
            if on_start is not None:
                on_start()
            for name, (res, said, new) in zip(names, done):
                if cache is not None:
                    cache.said[name] = said
                    cache.pending += new
                res.run.controller, res.run.reference = name, st.reference
                results[name] = res
                if on_result is not None:
                    on_result(name, res)
        return results
    if on_start is not None:
        on_start()
    for name in names:
        log(f"synthesizing {name} ...")
        ctl, run = run_controller(st, name, exp.seed, exp.options_of(name), exp.plant_fields, progress=True,
                                  cache=cache)
        results[name] = RunResult.of(st, ctl, run, name)
        if on_result is not None:
            on_result(name, results[name])
    return results
