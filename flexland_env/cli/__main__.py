"""``python -m flexland_env.cli ARGS``: the ``flexland`` command."""

from . import main

raise SystemExit(main())
