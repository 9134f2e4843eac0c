"""``testbed certify``: a stability certificate for a PWA controller's switching (thesis Ch. 6)."""

from __future__ import annotations

import argparse

from testbed.cli.common import (
    common,
    controller_arg,
    duration,
    emit,
    log,
    model_of,
    option,
    plan_file,
    planner_constraints,
    planning,
    reference,
    refuse_planning_with_plan,
)


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser(
        "certify", help="stability certificate of a PWA controller's switching (LMIs, Clarabel)",
        description="Synthesizes the PWA controller on the default plan and certifies its tracking-error system "
        "under the switching its scheduler allows (region i to j within the +-window): a common quadratic "
        "Lyapunov function, else a piecewise quadratic one, else each region's decay with the dwell time that "
        "would be stable. The LMIs are solved by cvxpy with Clarabel (SCS as a named fallback), then checked "
        "independently: every LMI's eigenvalues in numpy and random switching sequences within the window. "
        "Prints the status, kind, decay rate (1/s), the margin (min over the switches of lambda_min(P_i - "
        "A_i^T P_j A_i) / lambda_max(P_i)) and the check; with --out, writes A_cl, P and pairs to a .npz file.")
    common(sp)
    sp.add_argument("--controller", type=controller_arg, default="pwa",
                    help="a PWA controller: pwa, pwa-thesis, or a registered name or module:Class deriving from "
                    "controllers.pwa.PWA (default %(default)s)")
    planning(sp)
    plan_file(sp)
    reference(sp)
    duration(sp)
    option(sp)
    sp.add_argument("--out", help="write A_cl (L, 2n, 2n), P and pairs (M, 2) here, a .npz file (default: none)")
    sp.set_defaults(func=run, parser=sp)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    import numpy as np

    import controllers
    from controllers import certify as cert
    from controllers.pwa import PWA
    from testbed import artifacts
    from testbed.cli.simulate_command import study_options
    from testbed.errors import ConfigError
    from testbed.experiment import Experiment, pairs, realize, synthesize_on

    if args.out is not None:
        artifacts.check_writable(args.out, "--out", (".npz",))
    args.plant_field = None
    options, _ = study_options(args, [args.controller])
    cls, _ = controllers.resolve(args.controller)
    if not (isinstance(cls, type) and issubclass(cls, PWA)):
        raise ConfigError(f"certify needs a PWA controller (controllers.pwa.PWA or a subclass); {args.controller!r} "
                          f"is {cls.__name__}")
    refuse_planning_with_plan(args, parser)
    st = realize(Experiment.of(options={args.controller: options.get(args.controller, {})}, robot=model_of(args),
                               path=args.path_file, plan=args.plan_file, variant=args.variant, lam=args.lam, N=args.N,
                               planner_options=pairs(planner_constraints(args)), reference=args.reference,
                               duration=args.duration, controllers=(args.controller,)))
    log(f"synthesizing {args.controller} ...")
    ctl = synthesize_on(args.controller, st.robot, st.reference, **options.get(args.controller, {}))
    log(f"certifying {ctl.L} regions (LMIs, Clarabel) ...")
    K = np.concatenate([ctl.K_pos, ctl.K_vel], axis=2)
    A_cl = cert.closed_loop_maps(ctl.A, ctl.B, K, st.reference.Ts)
    c = cert.certify_maps(A_cl, cert.transitions(ctl.L, int(ctl.config.window)), st.reference.Ts)
    data = {"controller": args.controller, **c.as_dict(), "window": int(ctl.config.window)}
    if args.out is not None:
        data["file"] = str(artifacts.write_npz(args.out, A_cl=A_cl, P=c.P, pairs=c.pairs))
    chk = c.check
    lines = [f"{args.controller}: {c.status}" + (f" ({c.kind} Lyapunov function)" if c.certified else ""),
             f"regions {c.regions}, switches within +-{ctl.config.window} ({len(c.pairs)} pairs), servo period "
             f"{1e3 * st.reference.Ts:g} ms",
             f"decay rate of V   {c.decay_rate:.4g} 1/s" + (" (each region's own, not the switched system's)"
                                                          if c.kind == "decay" else ""),
             f"margin            {c.min_margin:.4g} (min over the switches of lambda_min(P_i - A_i^T P_j A_i) / "
             "lambda_max(P_i))",
             f"solver            {c.solver} ({c.solver_status}), {c.wall_s:.1f} s",
             f"numpy check       smallest LMI eigenvalue {c.lmi_min_eig:.6g} vs the solver's {c.solver_lmi_min_eig:.6g}"
             + (f" (relative gap {chk['relative_gap']:.1e})" if "relative_gap" in chk else ""),
             f"random switching  {chk.get('sequences', 0)} sequences of {chk.get('length', 0)} ticks: largest "
             f"V(e_k+1)/V(e_k) {chk.get('max_V_ratio', float('nan')):.6f}, largest final |e| "
             f"{chk.get('max_final_norm', float('nan')):.3g} (from |e_0| = 1)",
             f"spectral radius   {chk['spectral_radius']:.6f} (largest over the regions' own maps)"]
    if not c.certified:
        lines.insert(1, f"reason            {c.reason}")
    if "file" in data:
        lines.append(f"written           {data['file']} (A_cl, P, pairs)")
    emit(args, data, "\n".join(lines))
