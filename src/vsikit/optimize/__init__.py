"""Optimise operation: settings that meet a product spec at least energy and filler.

The pieces: product specifications (:mod:`~vsikit.optimize.spec`), machine limits
(:mod:`~vsikit.optimize.constraints`), objectives (:mod:`~vsikit.optimize.objectives`),
evaluators for one VSI or a plant (:mod:`~vsikit.optimize.evaluators`,
:mod:`~vsikit.optimize.plant_evaluator`), the optimiser
(:mod:`~vsikit.optimize.optimizer`) and what-if sweeps (:mod:`~vsikit.optimize.sweep`).
"""

from vsikit.optimize.constraints import Limit, capacity_limit
from vsikit.optimize.evaluators import (
    Evaluator,
    VSIEvaluator,
    calibrate_site,
    ideal_undersize,
    load_evaluator,
    site_case,
)
from vsikit.optimize.objectives import OBJECTIVES, Evaluation, Outcome, assess
from vsikit.optimize.optimizer import OptimizationResult, Optimizer
from vsikit.optimize.pareto import PARETO_OBJECTIVES, non_dominated
from vsikit.optimize.spec import (
    EnvelopeLimit,
    ProductSpec,
    SpecCheck,
    TargetCurve,
    load_spec,
    spec_from_dict,
)
from vsikit.optimize.sweep import SweepResult, evaluations_table, sweep
from vsikit.optimize.variables import Variable, design
from vsikit.optimize.vsi_case import VSICase, load_vsi_case, vsi_case_from_dict

__all__ = [
    "OBJECTIVES", "PARETO_OBJECTIVES", "EnvelopeLimit", "Evaluation", "Evaluator", "Limit",
    "OptimizationResult", "Optimizer", "Outcome", "ProductSpec", "SpecCheck", "SweepResult",
    "TargetCurve", "VSICase", "VSIEvaluator", "Variable", "assess", "calibrate_site",
    "capacity_limit", "design", "evaluations_table", "ideal_undersize", "load_evaluator",
    "load_spec", "load_vsi_case", "non_dominated", "site_case", "spec_from_dict", "sweep",
    "vsi_case_from_dict",
]
