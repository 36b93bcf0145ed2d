# The paper's Sec. IV.A probe with a polyurethane chassis (100 MPa, Poisson 0.4, 44 kg),
# three steel blocks (74 kg); released like the silicone probe (configs/paper_silicone.yaml).
# The explicit step would be 0.58 us (Kelvin-Voigt-limited, docs/DYNAMICS.md section 4), so this
# chassis runs on the implicit scheme (docs/DYNAMICS.md section 8): the shell implicit, contact
# explicit at half the per-point contact limit (0.23 ms here), the same step clear of the surface.
name: paper_polyurethane
asteroid:
  shape: bennu-radar              # the radar model (Nolan et al. 2013), shipped with the package
  gm: 4.892
  rotation_period: 15465.8052     # 4.296057 h
  gravity: {model: anchored, anchor_radius: 5.0}
  surface: {model: spherical_harmonics, degree: 16}
probe:
  material: polyurethane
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
  method: implicit
  safety: 0.5          # contact_dt: null takes safety x the per-point contact limit
  contact_dt: null
  dt: null
  theta: 0.5           # implicit midpoint: no numerical damping
  fast_flight: true
simulation:
  duration: 360.0
  sample_interval: 0.1
