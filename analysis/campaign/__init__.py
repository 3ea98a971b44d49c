"""Running campaigns: what runs, the runner, how large it may be, the commands' options.

- ``cases``: a campaign's cases with their stream indices, realisations, horizon and
  controllers, checked before any work;
- ``scenarios``: TOML scenario files (MODEL.md S13) as cases;
- ``run``: ``run_campaign`` (either engine), its rows, summary, tables and manifest;
- ``limits``: the memory and lane-step estimates every run is checked against;
- ``options``: the command-line options of the commands that run campaigns.

``run_campaign``, ``paper_cases``, ``CampaignCase`` and ``CampaignResult`` are the room's
entry points and are named here as well.
"""

from .cases import CampaignCase, paper_cases
from .run import CampaignResult, run_campaign

__all__ = ["CampaignCase", "CampaignResult", "paper_cases", "run_campaign"]
