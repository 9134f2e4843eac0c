"""Thesis Fig. 3.6: PID + feedforward on the jerk plan, flexible plant.

Run: python -m scenarios.fig_3_6_jerk
"""

from scenarios.pid_study import main

if __name__ == "__main__":
    raise SystemExit(main("jerk"))
