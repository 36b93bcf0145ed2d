# The paper's Sec. IV.A probe with a steel chassis (201 GPa, Poisson 0.28, 44 kg), three steel
# blocks (74 kg); released like the silicone probe (configs/paper_silicone.yaml).
# probe.model: rigid -- the whole probe one rigid body (docs/DYNAMICS.md section 6): the
# flexible steel chassis would need a 0.04 us explicit step. This is the stiff limit; the
# chassis' own deformation (a few micrometres under the landing loads) is not modelled.
name: paper_steel
asteroid:
  shape: bennu-radar              # the radar model (Nolan et al. 2013), shipped with the package
  gm: 4.892
  rotation_period: 15465.8052     # 4.296057 h
  gravity: {model: anchored, anchor_radius: 5.0}
  surface: {model: spherical_harmonics, degree: 16}
probe:
  material: steel
  thickness: 0.02
  edge_length: 0.1
  blocks: rigid
  curvature: tan
  model: rigid
initial:
  position: [0.0, 0.0, 260.0]
  velocity: [0.1, 0.1, -0.5]
  attitude: [1.0, 0.0, 0.0, 0.0]
  angular_velocity: [0.0, 0.0, 0.0]
integrator:
  method: symplectic_euler
  safety: 0.5
  fast_flight: true
simulation:
  duration: 360.0
  sample_interval: 0.1
