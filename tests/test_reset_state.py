"""Simulator.reset_state: a simulator put back to a start runs exactly as it did from it the first time."""

import dataclasses

import numpy as np
import pytest

from flexland_env.config import InitialConfig, load_scene
from flexland_env.dynamics import Simulator

#: coarse chassis 0.12 m above a plane under the anchored polyhedron gravity (which keeps an anchor).
SCENE = {"probe.edge_length": 0.15, "asteroid.surface.model": "plane", "integrator.fast_flight": False}
START = InitialConfig(position=(0.3, 0.0, 255.15), velocity=(0.02, 0.0, -0.1), attitude=(1.0, 0.0, 0.0, 0.0),
                      angular_velocity=(0.0, 0.05, 0.0))


@pytest.mark.parametrize("model", ["flexible", "rigid"])
def test_reset_state_reproduces_the_run_from_the_same_start_bit_for_bit(model):
    # one simulator (a new one may take a step differing in the last bit: the stable step comes from
    # an iterative eigenvalue solver with a random start)
    sim = Simulator(load_scene(None, {**SCENE, "probe.model": model, "initial.position": list(START.position),
                                      "initial.velocity": list(START.velocity),
                                      "initial.angular_velocity": list(START.angular_velocity)}))
    sim.advance(1.5)
    first = (sim.state.copy(), [e[:2] for e in sim.events], sim.ledger(), sim.metrics())
    assert first[1], "the run must reach the surface"
    # another start 7 m up (beyond the 5 m anchor radius) with jets on, then back to START
    sim.reset_state(dataclasses.replace(START, position=(0.3, 0.0, 262.0)))
    sim.set_jets(np.full((sim.probe.n_blocks, 3), 0.3))
    sim.advance(0.6)
    assert sim.ledger().jet_work != 0.0
    sim.reset_state(START)
    assert sim.state.time == 0.0 and sim.events == [] and len(sim.samples()["time"]) == 1
    assert sim.scene.initial == START and not np.any(sim.work.jet_force)
    sim.advance(1.5)
    state, events, ledger, metrics = first
    for field in dataclasses.fields(state):
        assert np.array_equal(getattr(state, field.name), getattr(sim.state, field.name)), field.name
    assert events == [e[:2] for e in sim.events]
    assert ledger == sim.ledger()
    assert metrics == sim.metrics()
