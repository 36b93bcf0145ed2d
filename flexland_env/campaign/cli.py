"""The campaign command: ``flexland campaign run|report`` (also ``python -m flexland_env.campaign``).

    python -m flexland_env.campaign run CAMPAIGN.yaml --out DIR [--workers N] [--address HOST:PORT]
        [--set FIELD=VALUE ...]
    python -m flexland_env.campaign report DIR

``run`` lands the campaign's landings into DIR (resuming what DIR is missing: the same command after a
kill runs only the rest); ``--set landings=40 --set seed=7`` sets campaign fields (a parameter as
``--set 'parameters.release.height={uniform: [0.1, 0.3]}'``); ``--workers N`` starts Ray here with N
CPUs (0: no Ray, one landing after another in this process); ``--address HOST:PORT`` joins a running
Ray cluster. ``report`` writes DIR/summary.json and the figures and prints the summary.
A wrong campaign, field or folder prints one line naming it and exits with status 2, writing nothing.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..config import ConfigError, parse_set


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="flexland campaign", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run a campaign's landings into a folder (resumes)",
                              description="Run a campaign's landings into --out, resuming what it is missing.")
    run.add_argument("campaign", metavar="CAMPAIGN.yaml", help="the campaign file (configs/campaign_*.yaml)")
    run.add_argument("--out", required=True, metavar="DIR", help="the campaign's folder (created; resumed)")
    run.add_argument("--workers", type=int, metavar="N",
                     help="CPUs of the local Ray instance (default: the machine's; 0: no Ray, this process)")
    run.add_argument("--address", metavar="HOST:PORT", help="join the Ray cluster whose head is at HOST:PORT")
    run.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                     help="set a campaign field (YAML value), e.g. --set landings=40 --set seed=7")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    report = commands.add_parser("report", help="summarise a campaign folder: summary.json and figures",
                                 description="Write DIR/summary.json and DIR/figures/*.png and print the summary.")
    report.add_argument("dir", metavar="DIR", help="a campaign folder written by 'run'")
    report.add_argument("--no-figures", action="store_true", help="write summary.json only")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            from .runner import run_campaign
            from .schema import load_campaign

            if args.workers is not None and args.workers < 0:
                raise ConfigError(f"--workers={args.workers}: must be >= 0")
            if args.workers == 0 and args.address:
                raise ConfigError("--workers=0 runs without Ray: it cannot join --address")
            campaign = load_campaign(args.campaign, parse_set(args.set))
            done = run_campaign(campaign, args.out, workers=args.workers, address=args.address,
                                progress=not args.quiet)
            print(json.dumps(done))
            return 0
        from .report import write_report

        summary = write_report(args.dir, figures=not args.no_figures)
        print(json.dumps(summary["headline"], indent=2))
        return 0
    except ConfigError as error:
        print("error: " + " ".join(str(error).split()), file=sys.stderr)
        return 2
