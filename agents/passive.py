"""The passive hard-landing baseline: zero thrust over the reset distribution, and the paper's case.

    flexland passive --episodes 20 --seed 0 [--json passive.json] [--config ENV] [--set FIELD=VALUE] [--rerun FILE.rrd]

(``python -m agents.passive`` is the same command.)

Runs ``--episodes`` episodes of FlexProbeLanding-v0 with every jet off, seeded ``seed, seed+1, ...``,
then the paper's deterministic case on its own (``paper_case=True``), and prints (and with ``--json``
writes) the outcome rates, the drift of the settled episodes (the centre of mass's ground distance
from first contact to rest, :mod:`flexland_env.dynamics.metrics`) as mean, median and 90th percentile, the time to rest, and the
horizontal distance of the centre of mass from the site at the end of every episode. ``--rerun``
records every step of every episode (runs ``/episode_<k>``, the paper's case ``/paper_case_0``) to
one rerun file (:mod:`flexland_env.recording`; open it with ``flexland view FILE.rrd``).
"""

from __future__ import annotations

import sys
import time

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)

OUTCOMES = ("settled", "overturned", "escaped", "time_limit", "failure")


def rollout(env: gym.Env, seed: int | None, controller=None) -> tuple[float, int, dict]:
    """One episode from ``env.reset(seed=seed)``: ``controller(observation) -> action`` each step (None: every
    jet off); returns the total reward, the number of steps and the last step's info."""
    observation, _ = env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    total, steps = 0.0, 0
    while True:
        action = zero if controller is None else controller(observation)
        observation, reward, terminated, truncated, info = env.step(action)
        total += reward
        steps += 1
        if terminated or truncated:
            return total, steps, info


def episode_record(seed: int | None, total: float, steps: int, info: dict) -> dict:
    """An episode's outcome, steps, landing metrics and total reward, from its last step's ``info``."""
    landing = info["landing"]
    return {"seed": seed, "outcome": info["outcome"], "steps": steps, "return": total,
            "drift": landing["drift"], "rest_time": landing["rest_time"],
            "first_contact_time": landing["first_contact_time"],
            "later_contact_times": landing["later_contact_times"],
            "drift_from_site": info["drift_from_site"], "material": info["material"],
            "failure": info.get("failure")}


def run_episode(env: gym.Env, seed: int | None) -> dict:
    """One zero-thrust episode; its outcome, steps, landing metrics and total reward."""
    return episode_record(seed, *rollout(env, seed))


def spread(values: list) -> dict | None:
    """Mean, median, 90th percentile and count of ``values`` (None when empty)."""
    if not values:
        return None
    v = np.asarray(values, dtype=float)
    return {"mean": float(v.mean()), "median": float(np.median(v)), "p90": float(np.percentile(v, 90)), "n": len(v)}


def summarise(episodes: list[dict]) -> dict:
    """Outcome rates, drift and time to rest over the episodes (drift and rest over settled ones)."""
    n = len(episodes)
    rates = {f"{o}_rate": sum(e["outcome"] == o for e in episodes) / n for o in OUTCOMES}
    settled = [e for e in episodes if e["outcome"] == "settled"]
    return {"episodes": n, "success_rate": rates.pop("settled_rate"), **rates,
            "drift_m": spread([e["drift"] for e in settled if e["drift"] is not None]),
            "time_to_rest_s": spread([e["rest_time"] for e in settled if e["rest_time"] is not None]),
            "final_distance_from_site_m": spread([e["drift_from_site"] for e in episodes]),
            "mean_return": float(np.mean([e["return"] for e in episodes]))}


def passive_baseline(episodes: int, seed: int, config: str | None = None, overrides: dict | None = None,
                     rerun: str | None = None) -> dict:
    """``episodes`` zero-thrust episodes seeded ``seed, seed+1, ...`` and the paper's case, on the env of
    ``config`` (a file or a built-in config's name; None: the defaults) with dotted ``overrides``: the summary,
    the paper's case, every episode and the wall time. ``rerun``: record every step to this ``.rrd`` file."""
    start = time.perf_counter()
    env = gym.make("FlexProbeLanding-v0", config=config, overrides=overrides)
    paper_env = gym.make("FlexProbeLanding-v0", config=config, overrides=overrides, paper_case=True)
    recording = None
    if rerun:
        from flexland_env.recording import Recording, RerunRecorder

        recording = Recording(rerun)
        env, paper_env = RerunRecorder(env, recording), RerunRecorder(paper_env, recording, prefix="paper_case")
    try:
        records = [run_episode(env, seed + i) for i in tqdm(range(episodes), unit="episode", desc="passive")]
        paper = run_episode(paper_env, None)
    finally:
        env.close()
        paper_env.close()
        if recording:
            recording.close()
    return {"distribution": summarise(records), "paper_case": paper, "episodes": records,
            "wall_seconds": time.perf_counter() - start}


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.passive ARGS``: the same as ``flexland passive ARGS``."""
    from flexland_env.cli import main as flexland

    return flexland(["passive", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    raise SystemExit(main())
