"""vsikit: vertical shaft impact crusher models and aggregate plant simulation.

The library is organised by concern: :mod:`vsikit.psd` (size grids and particle size
distributions), :mod:`vsikit.breakage` (selection and appearance functions),
:mod:`vsikit.vsi` (rotor kinematics, energy sources and the VSI unit), and the
command line in :mod:`vsikit.cli`.
"""

__version__ = "0.1.0"
