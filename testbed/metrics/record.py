"""Rerun recordings (``.rrd``) of closed-loop runs; replay with ``rerun FILE.rrd``.

One recording holds one or several runs side by side: per run the robot animated
from the simulated link poses, the TCP actual and reference traces, the
accelerometer, applied / feedforward / feedback torques with the limits, motor-side
and Cartesian errors and the controller's diagnostics, on a ``sim_time`` timeline.
Files are written to a temporary name and moved into place when complete.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

# the checks before the work live apart (no rerun import); named here too, where the scripts call them
from testbed.metrics.record_checks import DISPLAY_VARIABLES, check_spawn, check_writable  # noqa: F401

if TYPE_CHECKING:
    import mujoco

    from testbed.sim import Run

APP_ID = "m16ib-testbed"


def _geometry(rec: rr.RecordingStream, base: str, m: mujoco.MjModel, body: int) -> None:
    import mujoco

    for g in range(m.ngeom):
        if m.geom_bodyid[g] != body:
            continue
        size, pos, quat = m.geom_size[g], m.geom_pos[g], m.geom_quat[g]
        xyzw = [quat[1], quat[2], quat[3], quat[0]]
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        rgba = (np.clip(m.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            rec.log(f"{base}/{name}", rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[xyzw],
                                                 colors=[rgba], fill_mode="solid"), static=True)
        elif m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, quat)
            start = pos - R.reshape(3, 3)[:, 2] * size[1]
            rec.log(f"{base}/{name}", rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start],
                                                    quaternions=[xyzw], colors=[rgba]), static=True)


def _series(rec: rr.RecordingStream, path: str, t: np.ndarray, k: np.ndarray, values: np.ndarray,
            names: list[str]) -> None:
    values = np.asarray(values, float)
    if values.ndim == 1:
        values = values[:, None]
    rec.log(path, rr.SeriesLines(names=names), static=True)
    rec.send_columns(path, indexes=[rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("servo_tick", sequence=k)],
                     columns=rr.Scalars.columns(scalars=values))


def _log_run(rec: rr.RecordingStream, run: Run, mj_model: mujoco.MjModel, label: str) -> None:
    n = len(run.t)
    t, k = run.t, np.arange(n)
    base = f"runs/{label}"
    idx = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("servo_tick", sequence=k)]
    from testbed.model.plant import body_names, link_poses

    nj = run.theta.shape[1]
    joints = [f"j{i}" for i in range(1, nj + 1)]
    names = body_names(mj_model, nj)
    bodies = [mj_model.body(b).id for b in names]
    body_pos, body_quat = link_poses(mj_model, run.q, names)  # from the run's link angles, here: runs record none
    for b, (bid, name) in enumerate(zip(bodies, names)):
        ent = f"{base}/world/{name}"
        quat = body_quat[:, b][:, [1, 2, 3, 0]]
        rec.send_columns(ent, indexes=idx, columns=rr.Transform3D.columns(translation=body_pos[:, b],
                                                                         quaternion=quat))
        _geometry(rec, ent, mj_model, bid)
    H = run.H
    rec.log(f"{base}/world/tcp_reference", rr.LineStrips3D([run.tcp_ref[:H]], colors=[[60, 140, 255]]), static=True)
    rec.log(f"{base}/world/tcp_actual_trace", rr.LineStrips3D([run.tcp[:H]], colors=[[255, 80, 60]]), static=True)
    rec.send_columns(f"{base}/world/tcp", indexes=idx,
                     columns=rr.Points3D.columns(positions=run.tcp).partition([1] * n))
    e_theta = run.reference.theta_d[:n] - run.theta
    _series(rec, f"{base}/error/theta", t, k, e_theta, joints)
    _series(rec, f"{base}/error/tcp_mm", t, k, 1e3 * (run.tcp - run.tcp_ref), ["x", "y", "z"])
    _series(rec, f"{base}/accelerometer", t, k, run.acc, ["x", "y", "z"])
    for j in range(nj):
        vals = np.column_stack([run.u[:, j], run.u_ff[:, j], run.u_fb[:, j],
                                np.full(n, run.u_max[j]), np.full(n, -run.u_max[j])])
        _series(rec, f"{base}/torque/{joints[j]}", t, k, vals,
                ["applied", "feedforward", "feedback", "+limit", "-limit"])
    for key, val in run.diagnostics.items():
        v = np.asarray(val)
        if v.ndim >= 1 and len(v) == n and v.dtype.kind in "fiub":
            v = v.reshape(n, -1).astype(float)
            _series(rec, f"{base}/diagnostics/{key}", t, k, v, [f"{key}[{i}]" for i in range(v.shape[1])]
                    if v.shape[1] > 1 else [key])


def blueprint(labels: list[str]) -> rrb.Blueprint:
    """Default layout: one 3-D view per run, time series in tabs."""
    views3d = [rrb.Spatial3DView(origin=f"runs/{lb}/world", name=f"{lb}: robot and TCP") for lb in labels]
    tabs = []
    for what, title in [("error/theta", "motor-side error (rad)"), ("error/tcp_mm", "TCP error (mm)"),
                        ("accelerometer", "accelerometer (m/s^2)")]:
        tabs.append(rrb.Vertical(*[rrb.TimeSeriesView(origin=f"runs/{lb}/{what}", name=f"{lb}: {title}")
                                   for lb in labels], name=title))
    tabs.append(rrb.Vertical(*[rrb.TimeSeriesView(origin=f"runs/{lb}/torque", name=f"{lb}: torques (Nm)")
                               for lb in labels], name="torques"))
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views3d), rrb.Tabs(*tabs), column_shares=[2, 3]),
                         collapse_panels=True)


class Recording:
    """One ``.rrd`` written run by run (as a study's workers return them), in place when the block ends without an
    error (a failed study leaves no file, nor a partial one): ``with Recording(model, path, labels) as rec:
    rec.add(run, label)``. :func:`record` writes a list of runs through it.

    Parameters
    ----------
    mj_model : mujoco.MjModel
        The plant model (link geometry).
    path : str or Path
        The recording (checked writable here).
    labels : list of str
        Every run's name, in the order they will be added (the viewer's layout is made from them first).
    """

    def __init__(self, mj_model: mujoco.MjModel, path: str | Path, labels: list[str]) -> None:
        self.out = check_writable(path)
        self.mj_model, self.labels = mj_model, labels

    def __enter__(self) -> Recording:
        from contextlib import ExitStack

        from testbed.artifacts import atomic_path

        self._stack = ExitStack()
        tmp = self._stack.enter_context(atomic_path(self.out))
        self.rec = rr.RecordingStream(APP_ID)
        self.rec.save(str(tmp), default_blueprint=blueprint(self.labels))
        self.rec.log("runs", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        return self

    def add(self, run: Run, label: str) -> None:
        """Log ``run`` under ``label`` (one of the labels given)."""
        _log_run(self.rec, run, self.mj_model, label)

    def __exit__(self, *exc: Any) -> None:
        err = exc
        try:
            self.rec.flush()
        except BaseException as e:  # a recording that did not flush is not put in place
            err = (type(e), e, e.__traceback__)
            raise
        finally:
            self.rec.disconnect()
            self._stack.__exit__(*err)


def record(runs: Run | list[Run], mj_model: mujoco.MjModel, path: str | Path,
           labels: list[str] | None = None, spawn: bool = False) -> Path:
    """Write one ``.rrd`` with ``runs`` side by side; returns the final path.

    Parameters
    ----------
    runs : Run or list of Run
    mj_model : mujoco.MjModel
        The plant model (link geometry).
    path : str or Path
    labels : list of str, optional
        Names of the runs (default: the controller names).
    spawn : bool
        Also open the viewer on the finished file.
    """
    runs = runs if isinstance(runs, list) else [runs]
    labels = labels or [r.controller for r in runs]
    with Recording(mj_model, path, labels) as rec:
        for run, lb in zip(runs, labels):
            rec.add(run, lb)
    if spawn:
        spawn_viewer(rec.out)
    return rec.out


def spawn_viewer(path: str | Path) -> None:
    """Open the rerun viewer on the recording ``path`` (its own process)."""
    import subprocess
    import sys

    subprocess.Popen([sys.executable, "-m", "rerun", str(path)])


def read_entities(path: str | Path) -> dict[str, int]:
    """Entity paths in a recording with their row counts (headless read-back)."""
    from rerun.chunk import RrdReader

    counts: dict[str, int] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        ent = str(chunk.entity_path)
        counts[ent] = counts.get(ent, 0) + chunk.num_rows
    return counts
