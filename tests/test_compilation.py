"""The compiled kernels' cache (flexland_env.compilation): counting what is cached, and clearing it."""

import subprocess
import sys

from flexland_env.compilation import cached_kernels, clear_cache

#: a module of a few small kernels, quick to compile again.
MODULE = "flexland_env.contact"


def test_clearing_the_cache_removes_each_kernels_index_and_the_next_process_compiles_it_again():
    call = ("from flexland_env.contact import hertz_secant_stiffness, normal_force, turn_into_tangent_plane, "
            "friction_force; import numpy as np; hertz_secant_stiffness(1e7, np.inf, 0.02, 1e-3); "
            "normal_force(1e-3, 0.0, 1e5, 10.0); turn_into_tangent_plane(np.zeros(3), np.array([0.0, 0.0, 1.0])); "
            "friction_force(np.zeros(3), np.zeros(3), 1.0, 1e5, 10.0, 0.5, np.zeros(3), np.zeros(3))")
    subprocess.run([sys.executable, "-c", call], check=True)
    cached, total = cached_kernels((MODULE,))
    assert total == 4 and cached == total
    assert clear_cache((MODULE,)) == total
    assert cached_kernels((MODULE,)) == (0, total)
    assert clear_cache((MODULE,)) == 0, "nothing left to remove"
    subprocess.run([sys.executable, "-c", call], check=True)
    assert cached_kernels((MODULE,)) == (total, total)
