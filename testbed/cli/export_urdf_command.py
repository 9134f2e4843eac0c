"""``testbed export-urdf``: the rigid twin as a URDF (and an SRDF with the rotor parameters)."""

from __future__ import annotations

import argparse

from testbed.cli.common import common, emit, model_of


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("export-urdf", help="write the link-side URDF (rigid twin) and its SRDF",
                        description="Writes the link-side URDF the rigid twin is built from (lengths m, masses kg, "
                        "inertias kg m^2, reflected friction in <dynamics>, the rotors in <transmission>) to --out, "
                        "and next to it an SRDF with the rotor inertia and gear ratio per joint (pinocchio: "
                        "buildModelFromUrdf then loadRotorParameters gives the controllers' mass matrix); prints "
                        "both paths.")
    common(sp)
    sp.add_argument("--out", default="m16ib.urdf", help="URDF file to write, .urdf (default %(default)s; the SRDF "
                    "goes to the same name with .srdf)")
    sp.set_defaults(func=run, parser=sp)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from pathlib import Path

    from testbed import artifacts
    from testbed.model.robot import Robot
    from testbed.model.urdf import srdf_of

    urdf = artifacts.check_writable(args.out, "--out", (".urdf",))
    srdf = artifacts.check_writable(Path(urdf).with_suffix(".srdf"), "the SRDF")
    r = Robot.load(model_of(args))
    out = artifacts.write_text(urdf, r.urdf)
    out_s = artifacts.write_text(srdf, srdf_of(r.drive, r.n))
    emit(args, {"urdf": str(out), "srdf": str(out_s)}, f"URDF written to {out}\nSRDF written to {out_s}")
