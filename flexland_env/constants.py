"""Physical constants and reference numbers of the target body (SI units).

Every number the package uses for Bennu lives here, with its source, so a scene can
override it in one place. Sources: OSIRIS-REx values (Lauretta et al. 2019; Scheeres et al. 2019),
as collected in docs/DESIGN.md section 2.
"""

import math

#: Newtonian constant of gravitation [m^3 kg^-1 s^-2] (CODATA 2018).
G = 6.67430e-11

#: Bennu's gravitational parameter [m^3/s^2] (OSIRIS-REx, Scheeres et al. 2019).
BENNU_GM = 4.892
#: Bennu's mass [kg] (Lauretta et al. 2019).
BENNU_MASS = 7.329e10
#: Bennu's bulk density [kg/m^3] (Lauretta et al. 2019).
BENNU_DENSITY = 1190.0
#: Bennu's sidereal rotation period [s] (4.296057 h, Lauretta et al. 2019).
BENNU_ROTATION_PERIOD = 4.296057 * 3600.0
#: Bennu's spin rate about +z of the body frame [rad/s] (prograde in the body frame).
BENNU_SPIN_RATE = 2.0 * math.pi / BENNU_ROTATION_PERIOD
#: Bennu's volume implied by GM and bulk density [m^3] (about 0.0616 km^3, the v020 SPC value).
BENNU_VOLUME = BENNU_GM / (G * BENNU_DENSITY)
#: sha256 of the OSIRIS-REx radar shape model file "Bennu-Radar.obj" (Nolan et al. 2013).
BENNU_RADAR_SHA256 = "0aa41b9ce4c366bb72120e872f5a604ce5766063e6744e76bd4a68ed0f1d4f75"
#: names of the built-in shape models (flexland_env.asteroid.builtin): the Bennu radar model (Nolan et al.
#: 2013, packaged with flexland) and the synthetic Bennu-like body.
BUILTIN_SHAPES = ("bennu-radar", "synthetic-bennu-top")
#: the built-in body of a scene that names neither a built-in shape nor a shape file.
DEFAULT_BUILTIN_SHAPE = "synthetic-bennu-top"
