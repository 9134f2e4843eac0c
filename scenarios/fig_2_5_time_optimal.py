"""Thesis Fig. 2.5: PID + feedforward on the time-optimal plan, flexible plant.

Run: python -m scenarios.fig_2_5_time_optimal
"""

from scenarios.pid_study import main

if __name__ == "__main__":
    raise SystemExit(main("time-optimal"))
