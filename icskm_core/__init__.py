"""icskm_core: Iterative Closest Spectral Kernel Maps on triangle meshes.

No Qt, no VTK: arrays in, arrays out.  The main entry points::

    from icskm_core import read_mesh, match, PRESETS
    X, Y = read_mesh("a.off"), read_mesh("b.off")
    result = match(X, Y, PRESETS["default"], landmarks=[(0, 0), (10, 12), (99, 97)], init="landmarks")
    result.p2p_xy  # (n_x,) target vertex of each source vertex

For per-iteration control, iterate :func:`match_iter` (meshes) or
:func:`icskm.iterate` (arrays).
"""

from .errors import InputError, LandmarkError, MapFileError, MeshError
from .icskm import IterationState, Options, iterate, run
from .kernels import Kernel, parse_kernel
from .mesh import Mesh, read_mesh
from .pipeline import MatchResult, Phase, match, match_iter
from .presets import PRESETS
from .spectrum import Spectrum, compute_spectra, compute_spectrum

__all__ = [
    "InputError", "MeshError", "LandmarkError", "MapFileError",
    "Mesh", "read_mesh", "Spectrum", "compute_spectrum", "compute_spectra", "Kernel", "parse_kernel",
    "Options", "PRESETS", "IterationState", "iterate", "run",
    "Phase", "MatchResult", "match", "match_iter",
]
__version__ = "0.5.0"
