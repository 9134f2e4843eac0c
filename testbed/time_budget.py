"""The time budget a campaign, a seed range or an ensemble is refused by before any work (``--time-budget``).

A module of its own, outside :mod:`testbed.campaign`, so that the command line's help can name the defaults
without importing the campaign engine.
"""

from __future__ import annotations

from testbed.config import POSITIVE, require
from testbed.errors import ConfigError

# One run's time on one core, s, for the estimate a campaign is refused by before any work: a default-study
# run takes 1.2-2.5 s on one of this machine's 2 cores (PID to PWA, 4.74 s simulated) plus its share of a
# synthesis per worker (up to 1.5 s); 3 s keeps a loaded machine's runs inside the estimate.
RUN_ESTIMATE_S = 3.0
TIME_BUDGET_S = 3600.0  # the default budget of a campaign, s (--time-budget raises it)


def estimate_s(runs: int, jobs: int) -> float:
    """Estimated wall time of ``runs`` runs on ``jobs`` processes, s (:data:`RUN_ESTIMATE_S` per run)."""
    return RUN_ESTIMATE_S * runs / max(1, int(jobs))


def check_budget(runs: int, jobs: int, what: str, time_budget: float | None = None) -> float:
    """Refuse (:class:`ConfigError`) ``what`` of ``runs`` runs whose estimate is over ``time_budget`` s
    (default :data:`TIME_BUDGET_S`), before any work; returns the estimate."""
    budget = TIME_BUDGET_S if time_budget is None else float(time_budget)
    require(budget, "time budget (s)", POSITIVE)
    est = estimate_s(runs, jobs)
    if est > budget:
        fit = int(budget / RUN_ESTIMATE_S * max(1, int(jobs)))
        raise ConfigError(f"{what} has {runs} runs: about {est:.0f} s on {jobs} process(es), over the time budget of "
                          f"{budget:g} s; at most about {fit} runs fit (raise it with --time-budget S)")
    return est
