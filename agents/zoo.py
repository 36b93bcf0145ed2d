"""RL Zoo (``rl_zoo3``) formats of the PPO run config: ``hyperparams/ppo.yml`` and the committed policy's layout.

``hyperparams/ppo.yml`` holds the hyperparameters of ``configs/ppo.yaml`` in RL Zoo's format
(:func:`zoo_hyperparams`; a test keeps the two equal), so that

    python -m rl_zoo3.train --algo ppo --env FlexProbeLanding-v0 --gym-packages flexland_env \\
        -conf hyperparams/ppo.yml

trains the same PPO (RL Zoo steps the envs with its own ``DummyVecEnv`` of single envs, not the
native vector env). ``policies/rl_zoo/`` lays the committed policy out the way ``rl_zoo3.enjoy``
finds it: ``ppo/FlexProbeLanding-v0_50/FlexProbeLanding-v0.zip`` and the folder
``FlexProbeLanding-v0/`` with ``vecnormalize.pkl`` (both links to ``policies/ppo50/``, so the
files exist once) and ``config.yml`` (:func:`zoo_hyperparams` of the policy's run config):

    python -m rl_zoo3.enjoy --algo ppo --env FlexProbeLanding-v0 --gym-packages flexland_env \\
        -f policies/rl_zoo --exp-id 50 --no-render --deterministic -n 2000
"""

from __future__ import annotations

import yaml

from .ppo_config import ENV_ID, RunConfig

#: the committed policy's RL Zoo experiment id (``policies/rl_zoo/ppo/FlexProbeLanding-v0_50``).
ZOO_EXPERIMENT = 50
#: the env steps of ``hyperparams/ppo.yml``: RL Zoo has no wall-time limit (``configs/ppo.yaml`` stops after an hour,
#: 0.7 M steps on the native vector env); the committed policy's evaluations stood at their best from 0.1 M steps on.
ZOO_TIMESTEPS = 200_000
#: the committed policy's RL Zoo run folder, from the repository's root.
ZOO_FOLDER = f"policies/rl_zoo/ppo/{ENV_ID}_{ZOO_EXPERIMENT}"


def zoo_hyperparams(cfg: RunConfig, n_timesteps: int | None = None) -> dict:
    """The RL Zoo hyperparameters (one env's entry of a ``ppo.yml``) of the run config ``cfg``; ``n_timesteps``
    (None: the config's ``total_timesteps``) the steps to train. RL Zoo adds PPO's gamma to VecNormalize's
    arguments itself; its envs are ``gym.make`` with the config's env section as ``env_kwargs``."""
    p, n = cfg.ppo, cfg.normalize
    normalize = {"norm_obs": n.observation, "norm_reward": n.reward, "clip_obs": n.clip_obs,
                 "clip_reward": n.clip_reward}
    arch = list(p.net_arch)
    entry = {
        "n_envs": cfg.n_envs,
        "n_timesteps": float(cfg.total_timesteps if n_timesteps is None else n_timesteps),
        "policy": "MlpPolicy",
        "n_steps": p.n_steps,
        "batch_size": p.batch_size,
        "n_epochs": p.n_epochs,
        "gamma": p.gamma,
        "gae_lambda": p.gae_lambda,
        "clip_range": p.clip_range,
        "ent_coef": p.ent_coef,
        "vf_coef": p.vf_coef,
        "max_grad_norm": p.max_grad_norm,
        "target_kl": p.target_kl,
        "learning_rate": p.learning_rate,
        "normalize": repr(normalize),
        "policy_kwargs": f"dict(net_arch=dict(pi={arch}, vf={arch}), log_std_init={p.log_std_init})",
    }
    env = cfg.env.kwargs()
    if env["config"] is not None or env["overrides"]:
        entry["env_kwargs"] = env
    return {ENV_ID: entry}


HEADER = """# RL Zoo (rl_zoo3) hyperparameters of FlexProbeLanding-v0: configs/ppo.yaml's PPO in RL Zoo's format
# (written by python -m agents.zoo; a test keeps the two equal), trained for {steps} env steps:
#   python -m rl_zoo3.train --algo ppo --env FlexProbeLanding-v0 --gym-packages flexland_env \\
#       -conf hyperparams/ppo.yml --num-threads 1 --eval-freq -1
"""


def hyperparams_text(cfg: RunConfig, n_timesteps: int = ZOO_TIMESTEPS) -> str:
    """The text of ``hyperparams/ppo.yml`` for the run config ``cfg``."""
    return HEADER.format(steps=f"{n_timesteps:,}") + yaml.safe_dump(zoo_hyperparams(cfg, n_timesteps), sort_keys=False)


def committed_config_text(cfg: RunConfig) -> str:
    """The text of the committed policy's RL Zoo ``config.yml`` (its run config's hyperparameters)."""
    return yaml.safe_dump(zoo_hyperparams(cfg)[ENV_ID], sort_keys=False)


def main() -> int:
    """Write ``hyperparams/ppo.yml`` and the committed policy's RL Zoo ``config.yml`` from the run configs."""
    from flexland_env.resources import PACKAGE

    from .ppo_config import load_run_config

    root = PACKAGE.parent
    (root / "hyperparams" / "ppo.yml").write_text(hyperparams_text(load_run_config("ppo")))
    policy = load_run_config(root / "policies" / "ppo50" / "config.yaml")
    (root / ZOO_FOLDER / ENV_ID / "config.yml").write_text(committed_config_text(policy))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
