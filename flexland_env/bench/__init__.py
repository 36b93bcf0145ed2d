"""flexland's benchmarks (``flexland bench BENCHMARK``): one module per benchmark, each with
``add_arguments(parser)`` and ``run(args) -> dict``, the dict printed as one JSON object.

Each benchmark warms up (compiles) first, times repeats inside the same run and reports medians
and ratios, so figures taken on a shared, noisy machine stay comparable.
"""

#: benchmark name -> module of this package.
BENCHMARKS = {
    "gravity": "gravity",
    "surface": "surface",
    "shell": "shell",
    "directors": "directors",
    "step": "step",
    "env": "env",
    "landing": "landing",
    "implicit": "implicit",
    "render": "render",
    "mujoco": "mujoco_peer",
}
