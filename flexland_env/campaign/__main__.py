"""``python -m flexland_env.campaign``: the campaign command (:mod:`flexland_env.campaign.cli`)."""

from .cli import main

raise SystemExit(main())
