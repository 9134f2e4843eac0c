"""How far stage 2's answer moves with the floating-point rounding: ``testbed identify`` with one BLAS thread
(the testbed's setting) and with OpenBLAS at two threads, on the same code and prior.

A thread count changes only the order of the sums inside OpenBLAS's products (the last bits). Stage 1
moves by about 1e-7 relative with it; stage 2 fits closed-loop runs from there, and its optimizer could take
another path. This runs the whole identification in a fresh process per setting (a copy of the shipped model
folder, the committed prior) and prints, per setting, stage 2's status, each stiffness with its interval, and
whether the other setting's answer lies inside it, and for every fitted number (each ``log K``, each factor of
``Delta``, K_I's log scale) how far it moved against its own interval's half-width (issue 39 asks for under one),
and how far the farthest end of each interval moved against the same half-width (the reproduction test's
:mod:`testbed.identify.reproduce` holds both to a tenth).

Run: python -m scenarios.identify_rounding [--json]   (two identifications: about 12 minutes on 2 cores)
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed import BLAS_THREADS
from testbed.model.robot import DEFAULT_MODEL

SETTINGS = (1, 2)  # BLAS threads per process: the testbed's, and OpenBLAS's own on a 2-core machine


def identify_with(threads: int) -> dict[str, Any]:
    """Stage 2 of ``testbed identify --json`` in a fresh process with ``threads`` BLAS threads."""
    env = {**os.environ, **dict.fromkeys(BLAS_THREADS, str(threads))}
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d) / DEFAULT_MODEL.parent.name
        shutil.copytree(DEFAULT_MODEL.parent, folder)
        r = subprocess.run([sys.executable, "-m", "testbed.cli", "identify", "--model",
                            str(folder / DEFAULT_MODEL.name), "--prior", str(DEFAULT_MODEL.parent / "prior.json"),
                            "--json"], env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"identify with {threads} BLAS thread(s) failed: {r.stderr.strip().splitlines()[-1:]}")
    out = json.loads(r.stdout)
    s2 = out["stage2"]
    values = {p["name"]: p["value"] for p in out["parameters"]}
    c = out.get("stage1c") or {}
    return {"stage1c_alpha": c.get("alpha"), "stage1c_nfev": c.get("nfev"), "stage1_values": values,
            "status": s2["status"], "K": s2["K"], "interval": s2["interval"], "delta": out["delta"]["value"],
            "delta_interval": out["delta"]["interval"], "delta_names": out["delta"]["names"],
            "ki": out["K_I"]["scale"], "ki_interval": out["K_I"]["interval"],
            "converged": sum(bool(st["converged"]) for st in s2["starts"]), "starts": len(s2["starts"]),
            "held": sum(bool(st["consistent"]) for st in s2["starts"])}


def study() -> dict[str, Any]:
    """Both settings' stage 2 and, per joint, whether each answer lies in the other's interval."""
    res = {f"blas_threads_{t}": identify_with(t) for t in SETTINGS}
    a, b = (res[f"blas_threads_{t}"] for t in SETTINGS)
    for x, y in ((a, b), (b, a)):
        iv = np.asarray(x["interval"])
        k = np.asarray(y["K"])
        x["holds_other"] = [bool(lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9)) for v, (lo, hi) in zip(k, iv)]
    res["log10_K_change"] = (np.log10(np.asarray(b["K"])) - np.log10(np.asarray(a["K"]))).tolist()
    # every fitted number's move against its own (the one-thread answer's) interval half-width
    ivk = np.log(np.asarray(a["interval"]))
    move_k = np.abs(np.log(np.asarray(b["K"])) - np.log(np.asarray(a["K"]))) / np.maximum((ivk[:, 1] - ivk[:, 0]) / 2,
                                                                                          1e-300)
    ivd = np.asarray(a["delta_interval"])
    move_d = np.abs(np.asarray(b["delta"]) - np.asarray(a["delta"])) / np.maximum((ivd[:, 1] - ivd[:, 0]) / 2, 1e-300)
    ivi = np.log(np.asarray(a["ki_interval"]))  # K_I's scale, in log as it is fitted
    move_i = abs(np.log(b["ki"]) - np.log(a["ki"])) / max((ivi[1] - ivi[0]) / 2, 1e-300)
    names = [f"spring{j + 1}.K" for j in range(len(move_k))] + list(a["delta_names"]) + ["K_I.scale"]
    moves = np.r_[move_k, move_d, move_i]
    res["moves_over_half_width"] = dict(zip(names, moves.tolist(), strict=True))
    res["largest_move"] = {"name": names[int(np.argmax(moves))], "over_half_width": float(moves.max())}
    # the interval ends too (the reproduction test holds them to a tenth of the half-width)
    half = np.r_[(ivk[:, 1] - ivk[:, 0]) / 2, (ivd[:, 1] - ivd[:, 0]) / 2, (ivi[1] - ivi[0]) / 2]
    ends = [np.c_[np.log(np.asarray(x["interval"])).T, np.asarray(x["delta_interval"]).T,
                  np.log(np.asarray(x["ki_interval"]))[:, None]] for x in (a, b)]
    end_moves = np.abs(ends[1] - ends[0]).max(axis=0) / np.maximum(half, 1e-300)
    res["largest_end_move"] = {"name": names[int(np.argmax(end_moves))], "over_half_width": float(end_moves.max())}
    # where stage 2's inputs moved: stage 1c's answer and every stage-1 parameter (relative)
    va, vb = a["stage1_values"], b["stage1_values"]
    rel = {n: abs(vb[n] - va[n]) / max(abs(va[n]), 1e-300) for n in va if not n.startswith("spring")}
    top = max(rel, key=rel.get)
    res["stage1_largest_relative_move"] = {"name": top, "relative": rel[top]}
    if a["stage1c_alpha"] is not None:
        res["stage1c_alpha_move"] = float(np.max(np.abs(np.subtract(b["stage1c_alpha"], a["stage1c_alpha"]))))
    return res


def report(res: dict[str, Any]) -> str:
    """The human text of :func:`study`'s result."""
    lines = ["stage 2 of testbed identify, fresh process per setting (K in Nm/rad, [90 % interval], * : the other "
             "setting's K lies outside it):"]
    for t in SETTINGS:
        r = res[f"blas_threads_{t}"]
        lines.append(f"  {t} BLAS thread(s): {r['converged']} of {r['starts']} starts converged, {r['held']} held in "
                     "the intervals; Delta factors "
                     + " ".join(f"{v:+.3f}" for v in r["delta"]))
        lines.append("    " + "  ".join(f"K{j + 1} {k:.4g} [{lo:.4g}, {hi:.4g}]{'' if ok else '*'}"
                                        for j, (k, (lo, hi), ok) in enumerate(zip(r["K"], r["interval"],
                                                                                  r["holds_other"]))))
    lines.append("  log10 K change (2 threads against 1): " + " ".join(f"{v:+.3f}" for v in res["log10_K_change"]))
    big = res["largest_move"]
    lines.append(f"  every fitted number's move / its 90 % half-width: largest {big['over_half_width']:.2g} "
                 f"({big['name']}); " + ("all under 1" if big["over_half_width"] < 1 else "NOT all under 1"))
    end = res["largest_end_move"]
    lines.append(f"  every interval end's move / its 90 % half-width: largest {end['over_half_width']:.2g} "
                 f"({end['name']})")
    s1 = res.get("stage1_largest_relative_move")
    if s1 is not None:  # stage 2's inputs: stage 1's parameters, stage 1c's move along the travel times' directions
        a, b = (res[f"blas_threads_{t}"] for t in SETTINGS)
        alpha = "" if a.get("stage1c_alpha") is None else (
            f"; stage 1c's alpha {', '.join(f'{v:.6f}' for v in a['stage1c_alpha'])} ({a['stage1c_nfev']} "
            f"evaluations) against {', '.join(f'{v:.6f}' for v in b['stage1c_alpha'])} ({b['stage1c_nfev']}), "
            f"largest move {res['stage1c_alpha_move']:.2g} standard deviations")
        v1, v2 = (r["stage1_values"][s1["name"]] for r in (a, b))
        lines.append(f"  stage 2's inputs: the largest relative move of a stage-1 parameter {s1['relative']:.2g} "
                     f"({s1['name']} {v1:.6g} -> {v2:.6g}){alpha}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parser("stage 2's answer against the BLAS thread count").parse_args(argv)
    res = study()
    emit(res, report(res), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
