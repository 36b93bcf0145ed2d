# The paper's successful landing (Sec. IV.B): silicone-rubber chassis (1 MPa, Poisson 0.4, 44 kg),
# three steel blocks (74 kg), chassis centre released at [0, 0, 260] m with [0.1, 0.1, -0.5] m/s,
# chassis parallel to the equator, 360 s.
# Asteroid: the Bennu radar model (built in). The synthetic Bennu-like body instead:
#   asteroid: {shape: synthetic-bennu-top}   (or --shape synthetic-bennu-top to scripts/land.py);
# another shape model: asteroid: {shape_file: path/to/model.obj, units: km}   (or --shape path/to/model.obj).
name: paper_silicone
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
initial:
  position: [0.0, 0.0, 260.0]
  velocity: [0.1, 0.1, -0.5]
  attitude: [1.0, 0.0, 0.0, 0.0]
  angular_velocity: [0.0, 0.0, 0.0]
integrator:
  method: symplectic_euler
  safety: 0.5
  fast_flight: true     # rigid probe in flight; measured error in docs/DYNAMICS.md
  free_dt: 0.005        # clear of the surface: 5 ms steps, damping implicit; measured error in docs/SPEED_ACCURACY.md
simulation:
  duration: 360.0
  sample_interval: 0.1
