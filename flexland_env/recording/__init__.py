"""Rerun recordings of landings and env rollouts (rerun-sdk 0.41.0, the ``viz`` extra).

Open a recording with ``flexland view FILE.rrd``. Everything is in the asteroid's rotating body frame,
metres, z up (the spin axis); time is the ``sim_time`` timeline in simulated seconds.

API::

    from flexland_env.recording import Recording, RerunRecorder, run_recorded

    with Recording("landing.rrd", sim) as rec:        # streams to the file from here on
        run_recorded(sim, rec, until=20.0)           # sim.run with a frame per sample
    # or by hand, between sim.advance calls:
    with Recording("run.rrd", sim, run="episode_0", site=site) as rec:
        rec.frame(scalars={"reward/total": r}, jets=forces)   # time: sim.state.time by default
        rec.start_run(other_sim, "episode_1", site=other_site)  # another run in the same file

    env = RerunRecorder(gym.make("FlexProbeLanding-v0"), "rollouts.rrd", every=1)  # gymnasium.Wrapper

``Recording(path, sim=None, *, run="landing", site=None, patch_half_width=15, patch_spacing=0.5,
trajectory_points=250)``: ``frame(time=None, scalars=None, jets=None)`` logs one frame (jets (B, 3)
[N, body frame], default the simulator's current jet force; scalars name -> finite number);
``note(text, error=False)`` a line of text; ``flush()``; ``close()``. The ``with`` block closes the
file also when the run raises (the error is written to ``/<run>/events``); a process killed
outright leaves the file readable up to the batcher's last write (about once a second; tested for
an exception, not for a kill).

Entities (``<run>`` is ``landing`` for ``flexland land``, ``episode_<k>`` for the env):

=====================================  ==========================  =============================================
entity                                 archetype                   what
=====================================  ==========================  =============================================
``/asteroid/shape``                    Mesh3D, static              the shape model, all facets (5120 on the
                                                                   built-in body), logged once
``/<run>/site/surface``                Mesh3D, static              the *contact* surface (the scene's surface
                                                                   model) on a 0.5 m grid, 30 m x 30 m around
                                                                   the site: what the probe touches (on the
                                                                   default scene the shape's facets lie 0.6-1.4 m
                                                                   below it there)
``/<run>/site/point``                  Points3D, static            the landing site
``/<run>/probe/chassis``               Mesh3D                      the deforming chassis mid-surface
``/<run>/probe/blocks``                Cylinders3D                 the three steel blocks (pose fitted to their
                                                                   footprint vertices)
``/<run>/probe/centre_of_mass``        Points3D                    the probe's centre of mass
``/<run>/probe/trajectory``            LineStrips3D                its path so far (thinned beyond 250 points)
``/<run>/probe/contacts``              Points3D                    the chassis points in contact this frame
``/<run>/probe/jets``                  Arrows3D                    jet forces at the blocks, 0.5 m per N
``/<run>/scalars/energy``              Scalars, 12 series          the energy ledger [J], series named by term
``/<run>/scalars/height``, ``drift``,  Scalars                     centre of mass above the surface [m], its
``speed``, ``contact_fraction``                                    horizontal distance from the site [m], speed
                                                                   [m/s], fraction of points in contact
``/<run>/scalars/reward/<term>``       Scalars                     env reward terms and ``total`` (RerunRecorder)
``/<run>/events``                      TextLog                     touchdowns, lift-offs, the end, errors
=====================================  ==========================  =============================================

The file also carries a viewer layout (a rerun blueprint): a tab per run (the first ten) with a
close-up of its site and probe, its energy and other plots and its events, and a tab of the whole
asteroid with every probe.

:mod:`.geometry` is the only module that reads the simulator; :mod:`.readback` reads files back.
"""

from .readback import summarise
from .stream import RERUN_VERSION, TIMELINE, Recording, run_recorded
from .wrapper import RerunRecorder

__all__ = ["RERUN_VERSION", "TIMELINE", "Recording", "RerunRecorder", "run_recorded", "summarise"]
