"""Controllers of FlexProbeLanding: the passive baseline (:mod:`.passive`, ``flexland passive``), PPO training
(:mod:`.train_ppo`, ``flexland train``), evaluation against the passive probe (:mod:`.evaluate`, ``flexland
evaluate``) and the SB3 adapter for any Gymnasium vector env (:mod:`.sb3_vec`). ``python -m agents.passive`` (and
the others) run the same commands."""
