"""Landing campaigns: Monte Carlo outcome statistics of a probe design, on one machine or a Ray cluster.

* :mod:`~flexland_env.campaign.schema`: the campaign file, validated at load;
* :mod:`~flexland_env.campaign.distributions`: the parameters' distributions and designs;
* :mod:`~flexland_env.campaign.engine`: one task's landings, one row each;
* :mod:`~flexland_env.campaign.store`: the output folder, Parquet chunks written atomically, resume;
* :mod:`~flexland_env.campaign.runner`: the chunks on Ray (or in this process);
* :mod:`~flexland_env.campaign.report`: outcome probabilities, dispersion, sensitivity, figures;
* :mod:`~flexland_env.campaign.cli`: ``flexland campaign run|report`` (``python -m flexland_env.campaign``).

docs/CAMPAIGNS.md has a worked example.
"""

from .schema import Campaign, build_campaign, load_campaign

__all__ = ["Campaign", "build_campaign", "load_campaign"]
