"""Scenario campaigns: Monte Carlo and grid verification of a formation controller at scale.

``campaign(problem, sweep=None, *, workers=None, dask=None, out=None, resume=False, progress=True)``
expands a :class:`Sweep` (a problem file's ``[campaign]`` section, :func:`sweep_from_dict`) into
seeded scenarios -- gains, lost agents, uncertain agents, graph families, latencies, initial
layouts, controllers to compare -- runs the analysis (k*, margins, Assumption 1 after losses)
and a short simulation of each on local processes or a Dask cluster, and returns a
:class:`CampaignResult`: a tidy table (saved as CSV, resumable), statistics and plots.
"""

from .runner import campaign, make_context, scenarios
from .scenario import Context, run_scenario
from .summary import CampaignResult, plot_success, success_by
from .sweep import GRAPHS, PARAMETERS, Sweep, expand, sweep_from_dict

__all__ = ["campaign", "Sweep", "CampaignResult", "sweep_from_dict", "scenarios", "expand", "run_scenario",
           "make_context", "Context", "success_by", "plot_success", "PARAMETERS", "GRAPHS"]
