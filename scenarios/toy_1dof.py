"""Thesis Sec. 5.3.1 / 5.4.4, Figs. 5.3 and 5.7: PWA on the 1-DOF arm. Run: python -m scenarios.toy_1dof --json"""

from scenarios.toys import main

if __name__ == "__main__":
    raise SystemExit(main("1dof"))
