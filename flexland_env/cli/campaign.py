"""Run and report campaigns of landings (the ``campaign`` extra).

    flexland campaign run ...
    flexland campaign report ...

Everything after ``campaign`` goes to :func:`flexland_env.campaign.cli.main`, which has its own
``--help``.
"""

from __future__ import annotations

from . import common

HELP = "run and report campaigns of landings (flexland campaign --help)"


def forward(argv: list[str]) -> int:
    """``flexland campaign ARGV``: ``flexland_env.campaign.cli.main(ARGV)``."""
    try:
        from ..campaign.cli import main
    except ImportError as error:
        return common.fail("campaign", f"campaign is not available ({error}); install the campaign extra: "
                                       f"pip install 'flexland-env[campaign]'")
    return main(list(argv))
