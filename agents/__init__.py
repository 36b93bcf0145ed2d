"""Controllers of FlexProbeLanding: the passive baseline (``python -m agents.passive``), PPO training
(``python -m agents.train_ppo``) and evaluation against the passive probe (``python -m agents.evaluate``)."""
