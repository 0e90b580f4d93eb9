# The compiled core (crates/py); its submodules are re-exported as pbd.quat, pbd.dmp, ...
from pbd import dmp as dmp
from pbd import dualarm as dualarm
from pbd import learn as learn
from pbd import log as log
from pbd import quat as quat

__all__ = ["__version__", "quat", "dmp", "log", "dualarm", "learn"]

__version__: str
