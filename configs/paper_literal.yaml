# The paper's own model as printed (Sec. III-IV), on its silicone landing (configs/paper_silicone.yaml: 1 MPa
# silicone-rubber chassis, 44 kg, three 74 kg steel blocks, released at [0, 0, 260] m with [0.1, 0.1, -0.5] m/s).
# Each switch below sets one place where the paper can be read more than one way to its literal reading
# (docs/DESIGN.md section 2, docs/PAPER.md):
# * probe.bending: hinge -- Eq. 9 as printed, one rank-one bending strain per hinge;
# * contact.law: per_point -- Eqs. 13-15 per mass point as printed, so the contact's total stiffness and
#   damping grow with the number of points that touch;
# * contact.damping_mass: point -- each mass point's own mass in Eq. 14's damping;
# * the paper's integrator, RK45 (scipy's, at the landing benchmark's tolerances: rtol 1e-4, atol 1e-7 m), with
#   the rigid fast path in flight, whose error is measured in docs/DYNAMICS.md (the paper integrates the flight too).
name: paper_literal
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
  bending: hinge
contact:
  law: per_point
  damping_mass: point
initial:
  position: [0.0, 0.0, 260.0]
  velocity: [0.1, 0.1, -0.5]
  attitude: [1.0, 0.0, 0.0, 0.0]
  angular_velocity: [0.0, 0.0, 0.0]
integrator:
  method: rk45
  rtol: 1.0e-4
  atol: 1.0e-7
  fast_flight: true
simulation:
  duration: 360.0
  sample_interval: 0.1
