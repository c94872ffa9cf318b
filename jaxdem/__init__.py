"""jaxdem: a JAX discrete element method for bonded-particle models of quasi-brittle rock.

SI units inside (m, Pa, s, kg); compression positive. 2D uses unit thickness t = 1 m.
float64 is enabled on import (the library's default precision); float32 scenes cast their
arrays explicitly.
"""

import jax

jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
