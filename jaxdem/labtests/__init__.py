"""Numerical laboratory tests: the shared loading, set-up and result layer, and one module per
test (uniaxial and confined compression/tension, the Brazilian disk, the bending tests).

Every test speaks :class:`jaxdem.labtests.protocol.LabTest`; :func:`run_test` runs one,
:func:`run_tests` a batch of members as one compiled program.
"""

from jaxdem.labtests.bending import Bending, bending
from jaxdem.labtests.brazilian import Brazilian, brazilian
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.protocol import LabTest, Stage
from jaxdem.labtests.runner import run_test, run_tests
from jaxdem.labtests.setup import Setup, thesis_strengths
from jaxdem.labtests.uniaxial import Uniaxial, triaxial, uniaxial
from jaxdem.labtests.watch import Watch

__all__ = ["Bending", "Brazilian", "LabTest", "Loading", "Setup", "Stage", "Uniaxial", "Watch",
           "bending", "brazilian", "run_test", "run_tests", "thesis_strengths", "triaxial",
           "uniaxial"]
