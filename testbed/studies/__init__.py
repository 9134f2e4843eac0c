"""Layer 12, studies: the controller comparison (``compare``), its ensemble (``ensemble``), the error budget
(``budget``), the lambda sweep (``sweep``), the integrator step rule (``step_rule``) and what one plant can
produce (``bound``), each an experiment of
:mod:`testbed.experiment` run through its runner (or a campaign of them, :mod:`testbed.campaign`). The
thesis's studies as scripts live in the top-level ``scenarios`` package (``testbed run NAME``); the CLI is
``testbed.cli``."""
