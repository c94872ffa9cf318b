"""jaxdem: a JAX discrete element method for bonded-particle models of quasi-brittle rock.

SI units inside (m, Pa, s, kg); compression positive. 2D uses unit thickness t = 1 m.
Importing jaxdem enables JAX's 64-bit mode (``jax_enable_x64``) for the whole process: the
library's default precision is float64, and float32 scenes cast their arrays explicitly.
Other JAX code in the same process then gets float64 defaults too (README, Conventions).
"""

import jax

jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
