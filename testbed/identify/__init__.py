"""Layer 11, the identification of the model's estimates from the thesis's own numbers (``testbed identify``).

1. **What the gains fix** (:mod:`~testbed.identify.home`): the home quantities (motor-side inertia,
   gravity stiffness, viscous and Coulomb friction) of an effective home model fitted to the six
   printed gain matrices, each weighted by its path uncertainty, at every start of a family of ways to
   leave rest; each quantity gets a 90 % interval (covariance plus the family's spread).
2. **The physical model closest to the prior** (:mod:`~testbed.identify.stage1`) that reproduces them:
   link inertials, the payload's turn, rotor inertias, friction, in the prior's physical bounds.
   Then **the thesis's travel times** (:mod:`~testbed.identify.travel`, stage 1c) on the folder's path move
   them along the combinations the times see, stage 1b's posterior as the prior.
3. **The joint stiffnesses and the model error's size** (:mod:`~testbed.identify.stage2`) from the PID
   row's joint entries on the default plant (the Cartesian entries are reported), the spring damping
   from the cited damping ratio, from several starts.

The prior (:mod:`~testbed.identify.prior`, ``models/m16ib/prior.json``) is the start and the regularization
target, never the model file, so ``identify`` on the model it wrote reproduces it. Two uncertainties are
kept apart: the stage-1 intervals are our uncertainty about the synthesis model (the robot as its
controllers know it); the model error ``Delta`` (how the plant differs from it) is fitted in stage 2,
with its interval. Every plan is the default study's (the thesis's travel time).
"""

from __future__ import annotations

from testbed.identify.home import FAMILY, Start
from testbed.identify.model_io import check_estimates
from testbed.identify.pipeline import DELTA_NAMES, ROLES, _plan, delta_numerics, identify, rounding_warning
from testbed.identify.posterior import posterior_path
from testbed.identify.prior import DEFAULT_PRIOR, load_prior
from testbed.identify.writer import check_writable, update_readme, write_identified

__all__ = ["_plan", "DEFAULT_PRIOR", "DELTA_NAMES", "FAMILY", "ROLES", "Start", "check_estimates", "check_writable",
           "delta_numerics", "identify", "load_prior", "posterior_path", "rounding_warning", "update_readme",
           "write_identified"]
