"""Thesis Sec. 5.3.2, Figs. 5.5 and 5.6: PWA on the 2-DOF planar arm. Run: python -m scenarios.toy_2dof --json"""

from scenarios.toys import main

if __name__ == "__main__":
    raise SystemExit(main("2dof"))
