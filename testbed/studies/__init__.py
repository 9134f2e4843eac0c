"""Layer 8, studies: the default set-up (``study``), the controller comparison (``compare``), the
error budget (``budget``), the lambda sweep (``sweep``), campaigns (``campaign``), the model
identification (``identify``) and the thesis's published numbers (``thesis``). Thesis scenario
scripts on top of these live in the top-level ``scenarios`` package; the CLI is ``testbed.cli``."""
