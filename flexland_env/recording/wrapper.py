"""``RerunRecorder``: a Gymnasium wrapper that records every episode of FlexProbeLanding to one ``.rrd``."""

from __future__ import annotations

import gymnasium as gym

from .geometry import env_jets
from .stream import Recording


class RerunRecorder(gym.Wrapper):
    """Record an env's episodes with :class:`~flexland_env.recording.Recording`.

    ``RerunRecorder(env, path, every=1, prefix="episode")``: each ``reset`` starts a run
    ``/<prefix>_<k>`` (k = 0, 1, ...) at the episode's site and logs the start; every ``every``-th step and the last step of an
    episode log a frame with the reward terms (``scalars/reward/<term>`` and ``reward/total``)
    and the env's propellant left [N s]. The simulator is reached as ``env.unwrapped.sim``, the
    site as ``env.unwrapped.site`` (body frame [m]) and the jet forces through
    :func:`~flexland_env.recording.geometry.env_jets`; nothing else of the env is read. An exception
    in ``reset`` or ``step`` is written to the run's ``events`` and the file flushed before it
    propagates; ``close()`` finalises the file (a file never closed is still readable up to its
    last flush). ``path`` may instead be an open :class:`Recording` shared with other recorders
    (give each its own ``prefix``); it is then left open by ``close()``.
    """

    def __init__(self, env: gym.Env, path, every: int = 1, prefix: str = "episode", **recording_options):
        super().__init__(env)
        if not (isinstance(every, int) and every >= 1):
            raise ValueError(f"every={every!r}: must be an integer >= 1 (log every n-th env step)")
        self.every, self.prefix = every, prefix
        self._owned = not isinstance(path, Recording)
        self.recording = Recording(path, **recording_options) if self._owned else path
        self.episodes = 0
        self._steps = 0

    def _guarded(self, call, *args, **kwargs):
        try:
            return call(*args, **kwargs)
        except Exception as exc:
            self.recording.note(f"episode stopped: {type(exc).__name__}: {exc}", error=True)
            self.recording.flush()
            raise

    def reset(self, **kwargs):
        observation, info = self._guarded(self.env.reset, **kwargs)
        base = self.env.unwrapped
        self.recording.start_run(base.sim, f"{self.prefix}_{self.episodes}", site=base.site)
        self.episodes += 1
        self._steps = 0
        self.recording.frame(scalars={"propellant_left": info["propellant_left"]}, jets=env_jets(base), sim=base.sim)
        return observation, info

    def step(self, action):
        observation, reward, terminated, truncated, info = self._guarded(self.env.step, action)
        self._steps += 1
        if self._steps % self.every == 0 or terminated or truncated:
            scalars = {f"reward/{name}": value for name, value in info.get("reward_terms", {}).items()}
            scalars["reward/total"] = reward
            scalars["propellant_left"] = info["propellant_left"]
            base = self.env.unwrapped
            self.recording.frame(scalars=scalars, jets=env_jets(base), sim=base.sim)  # base.sim: the pose now
            if info.get("outcome") is not None:
                self.recording.note(f"episode ends: {info['outcome']}"
                                    + (f" ({info['failure']})" if info.get("failure") else ""))
        return observation, reward, terminated, truncated, info

    def close(self):
        try:
            if self._owned:
                self.recording.close()
        finally:
            super().close()
