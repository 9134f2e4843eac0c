"""Layer 3, trajectories: the planner's result ``Plan`` (its s-grid solution and time law), the 1 kHz
motor-side ``Reference``, the flexible-joint-aware reference and the toy studies' analytic primitive.

The planners (layer 4, the top-level ``planners`` package) produce Plans; controllers track References.
"""

from testbed.reference.flexible import FLEX_MARGIN, deflection, flexible_reference
from testbed.reference.plan import Plan
from testbed.reference.sampling import reference_from_trajectory
from testbed.reference.ticks import HOLD_S, TS_DEFAULT, Reference, check_sampling
from testbed.reference.timing import grid_times, linear_segments, servo_samples, time_law

__all__ = ["FLEX_MARGIN", "HOLD_S", "TS_DEFAULT", "Plan", "Reference", "check_sampling", "deflection",
           "flexible_reference", "grid_times", "linear_segments", "reference_from_trajectory", "servo_samples",
           "time_law"]
