"""Train a PPO policy on FlexProbeLanding-v0 (Stable-Baselines3), with checkpoints and resume.

    flexland train [--config ppo] [--set FIELD=VALUE ...] [--name NAME] [--resume] [--json [FILE]]

(``python -m agents.train_ppo`` is the same command.)

Everything of a run goes under ``runs/NAME/`` (``--runs-dir`` moves the parent):

* ``config.yaml``: the run config as used (``--set`` fields applied);
* ``checkpoints/step_<N>/``: every ``checkpoint.every_steps`` env steps the model, the VecNormalize
  statistics, the config and ``progress.json``, written atomically (:mod:`agents.checkpoints`);
  the newest ``checkpoint.keep`` are kept;
* ``final/``: the same four files at the end of training (``flexland evaluate --policy
  runs/NAME/final``);
* ``eval/from_step_<N>/evaluations.npz``: SB3's evaluation log of the session started at step N (the
  whole history, over resumes, is in ``progress.json``);
* ``tb/``: TensorBoard logs (``tensorboard --logdir runs``), including ``eval/mean_reward``, SB3's
  ``rollout/success_rate`` and the task's own figures under ``task/`` (:class:`TaskMetrics`: success,
  escape and overturn rates, drift, distance from the site, propellant used).

The envs are ``gym.make_vec(..., vectorization_mode=cfg.vectorization_mode)`` behind
:class:`agents.sb3_vec.GymnasiumVecEnv`, then SB3's VecMonitor, VecNormalize (observations and
rewards) and VecCheckNan (a NaN action, observation or reward stops the run naming it). A
deterministic evaluation runs on a separate env every ``evaluation.every_steps`` steps.

``--resume`` continues the run from its newest checkpoint with the run's saved config (``--set``
fields apply on top, e.g. ``--set total_timesteps=4000000``): the model, its step counter, the
optimiser state and the VecNormalize statistics are restored; the envs start new episodes, seeded
``seed + steps`` (a resumed run is not bit-identical to an uninterrupted one). A run killed at any
moment loses at most one checkpoint interval. Ctrl-C writes a checkpoint before stopping.
Training stops at ``total_timesteps`` or after ``max_wall_seconds`` of training (summed over resumes).
Prints a JSON summary at the end.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.vec_env import VecCheckNan, VecEnv, VecMonitor, VecNormalize
from tqdm import tqdm

import flexland_env  # noqa: F401  (registers FlexProbeLanding-v0)
from flexland_env.envs.config import load_env_config

from .checkpoints import latest_checkpoint, read_progress, save_checkpoint, save_policy, write_directory
from .ppo_config import RunConfig, make_vector_env


def wrap(cfg: RunConfig, venv: VecEnv, training: bool) -> VecCheckNan:
    """VecMonitor, a fresh VecNormalize (``training``: updating its statistics) and VecCheckNan over ``venv``."""
    normalized = VecNormalize(VecMonitor(venv), training=training, norm_obs=cfg.normalize.observation,
                              norm_reward=cfg.normalize.reward and training, clip_obs=cfg.normalize.clip_obs,
                              clip_reward=cfg.normalize.clip_reward, gamma=cfg.ppo.gamma)
    return VecCheckNan(normalized, raise_exception=True)


def new_model(cfg: RunConfig, env: VecEnv, tensorboard: Path) -> PPO:
    p = cfg.ppo
    return PPO("MlpPolicy", env, learning_rate=p.learning_rate, n_steps=p.n_steps, batch_size=p.batch_size,
               n_epochs=p.n_epochs, gamma=p.gamma, gae_lambda=p.gae_lambda, clip_range=p.clip_range,
               ent_coef=p.ent_coef, vf_coef=p.vf_coef, max_grad_norm=p.max_grad_norm, target_kl=p.target_kl,
               policy_kwargs={"net_arch": {"pi": list(p.net_arch), "vf": list(p.net_arch)},
                              "log_std_init": p.log_std_init},
               tensorboard_log=str(tensorboard), seed=cfg.seed, device=cfg.device, verbose=0)


class RunKeeper(BaseCallback):
    """Progress bar, checkpoints every ``checkpoint.every_steps``, and the wall-time limit."""

    def __init__(self, cfg: RunConfig, run_dir: Path, vecnormalize: VecNormalize, progress: dict):
        super().__init__()
        self.cfg, self.run_dir, self.vecnormalize, self.progress = cfg, run_dir, vecnormalize, progress
        self.wall_before = progress["wall_seconds"]
        self.started = time.perf_counter()
        self.last_saved = progress["num_timesteps"]
        self.last_path: Path | None = None
        self.stopped_by = "total_timesteps"
        self.bar = tqdm(total=cfg.total_timesteps, initial=progress["num_timesteps"], unit="step",
                        desc=f"PPO {cfg.name}", dynamic_ncols=True, mininterval=2.0)

    def wall_seconds(self) -> float:
        return self.wall_before + time.perf_counter() - self.started

    def _on_step(self) -> bool:
        self.bar.update(self.num_timesteps - self.bar.n)
        if self.num_timesteps - self.last_saved >= self.cfg.checkpoint.every_steps:
            self.save()
        limit = self.cfg.max_wall_seconds
        if limit is not None and self.wall_seconds() >= limit:
            self.stopped_by = "max_wall_seconds"
            return False
        return True

    def snapshot(self) -> dict:
        self.progress.update(num_timesteps=int(self.model.num_timesteps), wall_seconds=self.wall_seconds())
        return dict(self.progress)

    def save(self) -> Path:
        path = save_checkpoint(self.run_dir, int(self.model.num_timesteps), self.model, self.vecnormalize, self.cfg,
                               self.snapshot(), self.cfg.checkpoint.keep)
        self.last_saved, self.last_path = self.model.num_timesteps, path
        return path

    def close(self) -> None:
        self.bar.close()


class TaskMetrics(BaseCallback):
    """The task's figures of the training episodes that ended since the last log, to TensorBoard under ``task/``:
    ``success_rate`` (settled), ``escaped_rate``, ``overturned_rate``, ``drift_m`` (first contact to rest, settled
    episodes), ``distance_from_site_m`` (at the end) and ``propellant_used_Ns``. SB3 writes them with its
    ``rollout/`` figures (``rollout/success_rate`` too, from ``info["is_success"]``)."""

    def __init__(self, total_impulse: float):
        super().__init__()
        self.total_impulse = total_impulse
        self.ended: list[dict] = []

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"]):
            if done and info.get("outcome") is not None:
                self.ended.append(info)
        return True

    def _on_rollout_end(self) -> None:
        if not self.ended:
            return
        outcomes = [info["outcome"] for info in self.ended]
        for name in ("settled", "escaped", "overturned"):
            key = "success_rate" if name == "settled" else f"{name}_rate"
            self.logger.record(f"task/{key}", outcomes.count(name) / len(outcomes))
        drifts = [info["landing"]["drift"] for info in self.ended
                  if info["outcome"] == "settled" and info["landing"]["drift"] is not None]
        if drifts:
            self.logger.record("task/drift_m", float(np.mean(drifts)))
        self.logger.record("task/distance_from_site_m", float(np.mean([i["drift_from_site"] for i in self.ended])))
        self.logger.record("task/propellant_used_Ns",
                           float(np.mean([self.total_impulse - i["propellant_left"] for i in self.ended])))
        self.logger.record("task/episodes", len(self.ended))
        self.ended = []


class RecordEvaluation(BaseCallback):
    """After each EvalCallback evaluation: append its figures to the run's progress (kept across resumes)."""

    def __init__(self, progress: dict):
        super().__init__()
        self.progress = progress

    def _on_step(self) -> bool:
        results, lengths = self.parent.evaluations_results[-1], self.parent.evaluations_length[-1]
        self.progress["evaluations"].append({"num_timesteps": int(self.num_timesteps),
                                             "mean_reward": float(np.mean(results)),
                                             "std_reward": float(np.std(results)),
                                             "mean_length": float(np.mean(lengths)), "episodes": len(results)})
        return True


def train(cfg: RunConfig, run_dir: Path, resume: bool) -> dict:
    """Train (or continue) the run in ``run_dir``; returns the summary printed at the end."""
    torch.set_num_threads(cfg.torch_threads)
    checkpoint = latest_checkpoint(run_dir) if resume else None
    if resume and checkpoint is None:
        print(f"--resume: {run_dir} has no complete checkpoint yet; starting the run afresh", file=sys.stderr)
    run_dir.mkdir(parents=True, exist_ok=True)
    cfg.dump(run_dir / "config.yaml")
    tensorboard = run_dir / "tb"
    env = wrap(cfg, make_vector_env(cfg, cfg.n_envs), training=True)
    if checkpoint is not None:
        progress = read_progress(checkpoint)
        vecnormalize = VecNormalize.load(str(checkpoint / "vecnormalize.pkl"), env.venv.venv)
        vecnormalize.training, vecnormalize.norm_reward = True, cfg.normalize.reward
        env = VecCheckNan(vecnormalize, raise_exception=True)
        model = PPO.load(checkpoint / "model.zip", env=env, device=cfg.device, tensorboard_log=str(tensorboard))
        progress.setdefault("resumed_from", []).append(int(model.num_timesteps))
        print(f"resuming {run_dir} from {checkpoint.name} (step {model.num_timesteps})", file=sys.stderr)
    else:
        vecnormalize = env.venv
        model = new_model(cfg, env, tensorboard)
        progress = {"num_timesteps": 0, "wall_seconds": 0.0, "evaluations": [], "resumed_from": []}
    start = int(model.num_timesteps)
    progress["num_timesteps"] = start
    model.set_random_seed(cfg.seed + start)  # torch, numpy, the action space; training env i gets seed + start + i
    eval_env = wrap(cfg, make_vector_env(cfg, cfg.evaluation.n_envs), training=False)
    eval_env.seed(cfg.seed + start + 1_000_003)  # episodes other than the training ones
    keeper = RunKeeper(cfg, run_dir, vecnormalize, progress)
    keeper.model, keeper.last_path = model, checkpoint  # learn() sets the model too; a finished run skips learn()
    evaluation = EvalCallback(eval_env, n_eval_episodes=cfg.evaluation.episodes, deterministic=True,
                              eval_freq=max(cfg.evaluation.every_steps // cfg.n_envs, 1), verbose=0,
                              log_path=str(run_dir / "eval" / f"from_step_{start}"),
                              callback_after_eval=RecordEvaluation(progress))
    interrupted = False
    try:
        if cfg.total_timesteps > start:
            made = cfg.env.kwargs()
            metrics = TaskMetrics(load_env_config(made["config"], made["overrides"]).thrusters.total_impulse)
            model.learn(total_timesteps=cfg.total_timesteps - start, callback=[keeper, metrics, evaluation],
                        reset_num_timesteps=checkpoint is None, tb_log_name="PPO")
    except KeyboardInterrupt:
        interrupted, keeper.stopped_by = True, "interrupted"
    finally:
        keeper.close()
    last = keeper.save() if model.num_timesteps > keeper.last_saved or keeper.last_path is None else keeper.last_path
    final_progress = {**keeper.snapshot(), "stopped_by": keeper.stopped_by}
    write_directory(run_dir / "final", lambda tmp: save_policy(tmp, model, vecnormalize, cfg, final_progress))
    env.close()
    eval_env.close()
    wall = final_progress["wall_seconds"]
    summary = {"run_dir": str(run_dir), "start_timesteps": start, "num_timesteps": int(model.num_timesteps),
               "wall_seconds": wall, "stopped_by": keeper.stopped_by, "checkpoint": str(last),
               "final": str(run_dir / "final"),
               "session_steps_per_second": (model.num_timesteps - start) / max(time.perf_counter() - keeper.started,
                                                                               1e-9),
               "last_evaluation": progress["evaluations"][-1] if progress["evaluations"] else None}
    if interrupted:
        raise KeyboardInterrupt(summary)
    return summary


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.train_ppo ARGS``: the same as ``flexland train ARGS``."""
    from flexland_env.cli import main as flexland

    return flexland(["train", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    raise SystemExit(main())
