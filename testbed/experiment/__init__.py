"""Layer 9, the experiment: one frozen value (:class:`Experiment`) of what a study plans, synthesizes and runs,
the one function that makes it real (:func:`realize`: plan, reference, cached by content) and the one runner
(:mod:`testbed.experiment.runner`: a controller synthesized and run on it, a typed :class:`RunResult`). Every
study and the campaign's workers go through them; ``testbed.campaign`` depends on this layer, never the
reverse."""

from testbed.experiment.realize import check, realize, setup_key
from testbed.experiment.runner import (
    RunResult,
    gain_info,
    outputs,
    row_of,
    run_all,
    run_controller,
    simulate_on,
    synthesize,
    synthesize_on,
    units,
)
from testbed.experiment.value import DEFAULT_CONTROLLERS, DEFAULT_DURATION, Experiment, pairs

__all__ = ["DEFAULT_CONTROLLERS", "DEFAULT_DURATION", "Experiment", "RunResult", "check", "gain_info", "outputs",
           "pairs", "realize", "row_of", "run_all", "run_controller", "setup_key", "simulate_on", "synthesize",
           "synthesize_on", "units"]
