"""Evaluate a trained PPO policy against the passive probe on the same initial conditions.

    python -m agents.evaluate --policy runs/NAME/final --episodes 20 --seed 0 [--json FILE] [--figure FILE.png]
        [--rerun FILE.rrd] [--set FIELD=VALUE ...]

``--policy`` is a policy directory written by ``agents.train_ppo`` (``final/`` or a checkpoint) or the
``model.zip`` in one; the VecNormalize statistics (``vecnormalize.pkl``) and the run config
(``config.yaml``, whose ``env`` section builds the env) are read from beside it. Episode i of both
controllers is reset with seed ``seed + i``, so the two start from the same state (checked: the first
observations must be equal). The policy acts deterministically (the mean action).

Prints a table and (``--json``) writes, for each controller, the outcome rates (success = settled,
escape, overturn, time limit, numerical failure), the drift of the settled episodes (first contact
point to rest point, m; mean, median, 90th percentile), the time to rest [s], the propellant used
[N s] and the horizontal distance from the site at the end [m], with every episode's record; and
whether the learning goal holds (success >= 95% and >= 15 points above the passive probe, mean drift
<= a third of the passive probe's). ``--figure`` draws the distributions of drift, time to rest and
final distance from the site for both. ``--rerun`` records every step of both controllers' episodes
(runs ``/policy_<i>`` and ``/passive_<i>``) to one rerun file (:mod:`flexland_env.recording`).
``--set`` sets env config fields over the policy's own, e.g. ``--set scene.probe.model=flexible`` to fly a
policy trained on the rigid rung on the flexible chassis.
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)
from flexland_env.config import ConfigError, parse_set

from .passive import episode_record, rollout, spread, summarise
from .ppo_config import ENV_ID, RunConfig, load_run_config

CONTROLLERS = ("policy", "passive")


class Policy:
    """A trained PPO policy with its VecNormalize observation statistics: ``policy(observation) -> action``."""

    def __init__(self, path: str | Path):
        from stable_baselines3 import PPO

        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"--policy {path}: no such policy directory or model.zip")
        directory = path if path.is_dir() else path.parent
        model_file = directory / "model.zip" if path.is_dir() else path
        for needed in (model_file, directory / "vecnormalize.pkl", directory / "config.yaml"):
            if not needed.is_file():
                raise FileNotFoundError(f"--policy {path}: {needed} is missing (a directory written by "
                                        f"agents.train_ppo holds model.zip, vecnormalize.pkl and config.yaml)")
        self.model = PPO.load(model_file, device="cpu")
        with open(directory / "vecnormalize.pkl", "rb") as f:
            self.vecnormalize = pickle.load(f)  # noqa: S301 (our own file); statistics only, no env attached
        self.config: RunConfig = load_run_config(directory / "config.yaml")
        self.directory = directory

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        normalized = self.vecnormalize.normalize_obs(observation[None, :].astype(np.float32))
        action, _ = self.model.predict(normalized, deterministic=True)
        return action[0]


def env_kwargs(policy: Policy, overrides: dict | None) -> dict:
    """``gym.make`` keyword arguments of the policy's env with ``overrides`` set over its own."""
    kwargs = policy.config.env.kwargs()
    return {**kwargs, "overrides": {**kwargs["overrides"], **(overrides or {})}}


class _Watch:
    """A controller (None: every jet off) that also keeps the first observation it is given."""

    def __init__(self, controller, action_space):
        self.controller, self.first = controller, None
        self.zero = np.zeros(action_space.shape, dtype=action_space.dtype)

    def __call__(self, observation):
        if self.first is None:
            self.first = observation.copy()
        return self.zero if self.controller is None else self.controller(observation)


def evaluate(policy: Policy, episodes: int, seed: int, rerun: str | None = None, overrides: dict | None = None) -> dict:
    """Both controllers over episodes ``seed .. seed + episodes - 1``: their summaries and episode records.

    ``rerun``: record every step of both controllers' episodes to this ``.rrd`` file (runs ``/policy_<i>``
    and ``/passive_<i>``, :mod:`flexland_env.recording`). ``overrides``: env config fields set over the
    policy's own (e.g. ``{"scene.probe.model": "flexible"}``: the policy on the flexible chassis).
    """
    kwargs = env_kwargs(policy, overrides)
    envs = {name: gym.make(ENV_ID, **kwargs) for name in CONTROLLERS}
    env = envs["policy"]
    if env.observation_space != policy.model.observation_space or env.action_space != policy.model.action_space:
        raise ValueError(f"the policy's spaces {policy.model.observation_space}, {policy.model.action_space} are not "
                         f"the env's {env.observation_space}, {env.action_space}")
    recording = None
    if rerun is not None:
        from flexland_env.recording import Recording, RerunRecorder

        recording = Recording(rerun)
        envs = {name: RerunRecorder(e, recording, prefix=name) for name, e in envs.items()}
    total_impulse = env.unwrapped.config.thrusters.total_impulse
    records = {name: [] for name in CONTROLLERS}
    try:
        with tqdm(total=2 * episodes, unit="episode", desc="evaluate") as bar:
            for i in range(episodes):
                watches = {}
                for name, controller in (("policy", policy), ("passive", None)):
                    watches[name] = _Watch(controller, env.action_space)
                    total, steps, info = rollout(envs[name], seed + i, watches[name])
                    record = episode_record(seed + i, total, steps, info)
                    record["propellant_used"] = total_impulse - info["propellant_left"]
                    records[name].append(record)
                    bar.update()
                if not np.array_equal(watches["policy"].first, watches["passive"].first):
                    raise RuntimeError(f"episode {i} (seed {seed + i}) did not start from the same state for both "
                                       f"controllers; the env is not reproducible by seed")
    finally:
        for e in envs.values():
            e.close()
        if recording is not None:
            recording.close()
    summaries = {}
    for name in CONTROLLERS:
        summaries[name] = {**summarise(records[name]),
                           "propellant_used_Ns": spread([r["propellant_used"] for r in records[name]])}
    return {"summary": summaries, "goal": goal(summaries["policy"], summaries["passive"]), "episodes": records}


def goal(policy: dict, passive: dict) -> dict:
    """The learning goal (docs/RESULTS.md): success >= 95% and >= 15 points above the passive probe, mean drift <= 1/3 of its."""
    drift_policy = policy["drift_m"]["mean"] if policy["drift_m"] else None
    drift_passive = passive["drift_m"]["mean"] if passive["drift_m"] else None
    drift_ok = drift_policy is not None and drift_passive is not None and drift_policy <= drift_passive / 3
    success_ok = policy["success_rate"] >= 0.95 and policy["success_rate"] >= passive["success_rate"] + 0.15
    return {"success_rate_ok": bool(success_ok), "mean_drift_ok": bool(drift_ok), "met": bool(success_ok and drift_ok)}


def table(summaries: dict) -> str:
    """The two controllers' figures side by side, one metric a row."""
    rows = [("episodes", "episodes", "{:.0f}")]
    rows += [(f"{k} [%]", k, "{:.0%}") for k in ("success_rate", "escaped_rate", "overturned_rate",
                                                   "time_limit_rate", "failure_rate")]
    for key, label in (("drift_m", "drift (settled) [m]"), ("time_to_rest_s", "time to rest [s]"),
                       ("propellant_used_Ns", "propellant used [N s]"),
                       ("final_distance_from_site_m", "final distance from site [m]")):
        rows += [(f"{label} {stat}", (key, stat), "{:.3g}") for stat in ("mean", "median", "p90")]
    rows.append(("mean return", "mean_return", "{:.2f}"))

    def cell(summary, key, fmt):
        value = summary[key[0]][key[1]] if isinstance(key, tuple) and summary[key[0]] else (
            None if isinstance(key, tuple) else summary[key])
        return "-" if value is None else fmt.format(value).replace("%", "")

    lines = [f"{'':34s} {'policy':>10s} {'passive':>10s}"]
    lines += [f"{label:34s} " + " ".join(f"{cell(summaries[c], key, fmt):>10s}" for c in CONTROLLERS)
              for label, key, fmt in rows]
    return "\n".join(lines)


def plot(records: dict, path: str) -> None:
    """Drift, time to rest and final distance from the site, both controllers, as box plots with every episode."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SystemExit("--figure needs matplotlib: pip install -e '.[viz]'") from None
    panels = (("drift", "drift of settled episodes [m]", True), ("rest_time", "time to rest [s]", True),
              ("drift_from_site", "final distance from site [m]", False))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    rng = np.random.default_rng(0)  # horizontal jitter of the points only
    for ax, (key, label, settled_only) in zip(axes, panels):
        data = [[r[key] for r in records[c] if r[key] is not None and (not settled_only or r["outcome"] == "settled")]
                for c in CONTROLLERS]
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=[f"{c}\n(n={len(d)})" for c, d in
                                                                       zip(CONTROLLERS, data)], showfliers=False)
        for k, d in enumerate(data):
            ax.plot(k + 1 + rng.uniform(-0.08, 0.08, len(d)), d, "o", alpha=0.6, ms=4)
        if not any(data):
            ax.text(0.5, 0.5, "no settled episodes", transform=ax.transAxes, ha="center", va="center")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.suptitle("PPO policy against the passive probe, same initial conditions")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", required=True, metavar="PATH", help="policy directory (or its model.zip)")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per controller")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (then seed+1, ...)")
    parser.add_argument("--json", metavar="FILE", help="write the results here as JSON")
    parser.add_argument("--figure", metavar="FILE.png", help="draw the drift and time-to-rest distributions here")
    parser.add_argument("--rerun", metavar="FILE.rrd",
                        help="record both controllers' episodes to this rerun file (open it with: rerun FILE.rrd)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="set an env config field over the policy's own (YAML value), e.g. "
                             "--set scene.probe.model=flexible to fly the policy on the flexible chassis")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes {args.episodes}: must be at least 1")
    if args.rerun:
        try:
            import flexland_env.recording  # noqa: F401
        except ImportError as error:
            parser.error(f"--rerun: not available ({error}); it needs flexland_env.recording and rerun-sdk "
                         f"(pip install -e '.[viz]')")
    start = time.perf_counter()
    try:
        overrides = parse_set(args.set)
        policy = Policy(args.policy)
    except (FileNotFoundError, ConfigError) as error:
        parser.error(str(error))
    result = evaluate(policy, args.episodes, args.seed, args.rerun, overrides)
    result = {"command": " ".join(["python -m agents.evaluate", *(argv if argv is not None else sys.argv[1:])]),
              "policy": str(policy.directory), "env": env_kwargs(policy, overrides), "seed": args.seed,
              **result, "wall_seconds": time.perf_counter() - start}
    print(table(result["summary"]))
    print(json.dumps({"goal": result["goal"], "wall_seconds": result["wall_seconds"]}))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    if args.figure:
        plot(result["episodes"], args.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
