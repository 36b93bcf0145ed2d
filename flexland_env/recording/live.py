"""``LiveView``: what FlexProbeLanding's ``render_mode="human"`` shows, streamed to a rerun viewer.

Each episode is a run ``/episode_<k>`` of one :class:`~flexland_env.recording.Recording` whose
target is live (:data:`~flexland_env.recording.stream.LIVE_TARGETS`: by default "spawn", which
starts a rerun viewer and streams to it); every rendered step logs a frame: the chassis, the
blocks, the contacts, the jets, the energy ledger and the propellant left (the entities of the
package docstring).
"""

from __future__ import annotations

from .geometry import env_jets
from .stream import Recording, is_live


class LiveView:
    """Stream an env's episodes to a live rerun target (``target``: "spawn", "serve", "memory" or an address)."""

    def __init__(self, target: str = "spawn"):
        if not is_live(target):
            raise ValueError(f"render_target={target!r}: must be 'spawn', 'serve', 'memory' or a rerun+http:// "
                             f"address (to record to a file, wrap the env in RerunRecorder)")
        self.recording = Recording(target)
        self.episodes = 0
        self._time = None

    def show(self, env) -> None:
        """Log ``env``'s state now (unwrapped FlexProbeLanding); a time earlier than the last shown is a new
        episode, which starts a run."""
        time = env._time()  # simulated seconds of the episode
        if self._time is None or time < self._time:
            self.recording.start_run(env.sim, f"episode_{self.episodes}", site=env.site)
            self.episodes += 1
        self._time = time
        self.recording.frame(scalars={"propellant_left": env.impulse_left}, jets=env_jets(env), sim=env.sim)

    def close(self) -> None:
        self.recording.close()
