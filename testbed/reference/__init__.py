"""Layer 4, the reference: the planner's ``Plan`` and its 1 kHz motor-side ``Reference``
(``trajectory``), the flexible-joint-aware reference (``flexible``) and the toy studies' analytic
primitive (``primitives``). The planners (layer 3) live in the top-level ``planners`` package."""
