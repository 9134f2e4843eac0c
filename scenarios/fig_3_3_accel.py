"""Thesis Fig. 3.3: PID + feedforward on the accel plan, flexible plant.

Run: python -m scenarios.fig_3_3_accel
"""

from scenarios.pid_study import main

if __name__ == "__main__":
    raise SystemExit(main("accel"))
