# The paper's Fig. 11 "flexible straw hat": the probe of configs/paper_silicone.yaml (1 MPa silicone
# rubber, 2 cm, 44 kg; three steel blocks, 74 kg) with its chassis a spherical cap over the same
# 1 m rim instead of the flat disk, apex up (a hat on a table), released like the silicone probe.
# The dome rises 0.3 m over its rim (sphere radius 1.82 m); the paper gives no dimensions.
# The chassis centre (initial.position) is the centre of the rim circle.
name: paper_dome
asteroid:
  shape: bennu-radar              # the radar model (Nolan et al. 2013), shipped with the package
  gm: 4.892
  rotation_period: 15465.8052     # 4.296057 h
  gravity: {model: anchored, anchor_radius: 5.0}
  surface: {model: spherical_harmonics, degree: 16}
probe:
  material: silicone_rubber
  thickness: 0.02
  edge_length: 0.1
  blocks: rigid
  curvature: tan
  shape: dome
  dome_height: 0.3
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
  duration: 30.0
  sample_interval: 0.02
