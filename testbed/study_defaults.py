"""The default study's planner settings, in one place: the thesis's experiment (the jerk variant at lambda =
0.02, Sec. 4.3) on a grid of N = 1200 points, and the plant seed 0 (the identified model error).

A module that imports nothing: the planners' configs, the study set-up (:mod:`testbed.defaults`) and the
command line's help texts read these names, so that ``--help`` loads nothing heavy and no copy can drift.
"""

DEFAULT_VARIANT = "jerk"
DEFAULT_LAM = 0.02  # the jerk weight lambda of the experiment of Tables 4.1 and 5.1 (Sec. 4.3)
DEFAULT_N = 1200  # planner grid points N on s in [0, 1]
# the finest grid the planner takes: the largest measured to solve exactly (the jerk SOCP at N = 8000 on the default
# path: eq. (2.21) residual 4e-12, 16 s); at N = 10000 Clarabel stops at AlmostSolved with a residual of 2.0e-8, over
# the planner's 1e-8, after 38 s (measured 2026-12-24), so a finer grid would be refused after the work (issue 55)
N_MAX = 8000
MIN_N = 50  # coarsest grid accepted: t_f is 24-28 % off N = 4800 at N = 40 on the default path (README)
RAMPS = ("cbrt", "linear")  # the acceleration ramps of the accel and jerk planners (planners.options.AccelConfig)
DEFAULT_RAMP = RAMPS[0]  # a planner's, and a robot folder's without "ramp"
REFERENCES = ("rigid", "flexible")  # the 1 kHz reference's kinds: theta = G q, or flexible-joint-aware
# the travel time a study runs its plan at: as planned (testbed.defaults.duration_of; on the M-16iB's path fitted to
# the thesis's travel times under the rated speeds the jerk plan comes out a few percent faster than the thesis's,
# issue 51: docs/study.md)
DEFAULT_DURATION = "planned"
DURATION_WORDS = ("planned", "thesis")  # a duration in words: as planned, or the thesis's travel time

# the main job's controllers: the thesis's three, ATV and PWA also as the thesis's literal variants
DEFAULT_CONTROLLERS = ("pid", "atv", "pwa", "atv-thesis", "pwa-thesis")
DEFAULT_SEED = 0  # plant seed: 0 is the identified model error, k >= 1 a draw from its intervals


def parse_duration(duration: float | str | None) -> float | str | None:
    """A study's travel time as given: None or one of :data:`DURATION_WORDS` as it is, else a finite positive
    number of seconds. Raises :class:`testbed.errors.ConfigError` naming the value (the command line reads
    ``--duration`` with it, before any work)."""
    from testbed.config import POSITIVE, require
    from testbed.errors import ConfigError

    if duration is None or duration in DURATION_WORDS:
        return duration
    try:
        t = float(duration)
    except (TypeError, ValueError):
        raise ConfigError(f"duration must be 'thesis', 'planned' or a travel time in s, got {duration!r}") from None
    return require(t, "duration (a travel time in s)", POSITIVE)


BYTES_PER_POINT = 60_000  # peak memory per grid point of a jerk solve, bytes: 60 kB measured with cvxpy,
# 41 kB with the native assembly at N = 4800; the larger figure is kept as the guard's bound


def memory_estimate(N: int) -> float:
    """Rough peak memory of a solve on ``N`` grid points, bytes."""
    return float(N) * BYTES_PER_POINT


def available_memory() -> float:
    """The machine's physical memory, bytes (inf where the platform does not say)."""
    import os

    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return float("inf")


def check_grid_points(N: object) -> int:
    """A planner grid size N as given: an integer of at least :data:`MIN_N`, whose solve fits in half the
    machine's memory, and at most :data:`N_MAX`. Raises :class:`testbed.errors.ConfigError` naming the value (the
    command line reads ``--grid-points`` with it, before any work; the planners' configs check it with the same
    rule, and the time budget after it)."""
    from testbed.errors import ConfigError

    if not isinstance(N, int) or isinstance(N, bool) or N < MIN_N:
        raise ConfigError(f"grid points N must be an integer >= {MIN_N} (coarser grids give travel times tens of "
                          f"percent off), got {N!r}")
    need, have = memory_estimate(N), available_memory()
    if need > 0.5 * have:
        raise ConfigError(f"grid points N = {N} would need about {need / 2**30:.1f} GiB, more than half of the "
                          f"machine's {have / 2**30:.1f} GiB; use N <= {int(0.5 * have / BYTES_PER_POINT)}")
    if N > N_MAX:
        raise ConfigError(f"grid points N = {N} is above N_MAX = {N_MAX}, the finest grid the planner is "
                          "measured to solve exactly (finer grids end at the solver's accuracy, not a plan; "
                          "testbed.study_defaults.N_MAX); the thesis's grid is 1200")
    return N
