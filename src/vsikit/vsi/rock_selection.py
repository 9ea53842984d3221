"""A rock's selection on an energy source's class energies, whichever model it records.

:func:`rock_class_selection` gives, for class sizes ``x`` and per-class energy quantiles
``(m, n, n_e)`` with their weights, the share of each class that one impact breaks: thesis
Eq. 1 (``selection="eq1"``, through :func:`vsikit.vsi.quantile_selection.class_selection`)
or the log-normal strength per size (``selection="lognormal"``,
:func:`vsikit.breakage.strength.lognormal_selection`). :func:`progeny_energies` gives the
energies the rock's t-family is evaluated at: the impact energies under Eq. 1, the
size-normalised ``E E50_ref / E50(x)`` under the log-normal strength.

Examples
--------
>>> from vsikit.breakage import RockParameters
>>> x = np.array([0.01, 0.0025])
>>> e = np.full((1, 2, 3), 3000.0)
>>> w = np.full((1, 2, 3), 1 / 3)
>>> rock = RockParameters(1.0, 1.0, 1.0, selection="lognormal", e50_kj_kg=3.0,
...                       strength_sd=0.5, strength_size_exp=0.5)
>>> rock_class_selection(x, e, w, rock).round(4).tolist()  # half of 10 mm, less of 2.5 mm
[[0.5, 0.0828]]
>>> progeny_energies(x, e, rock)[0, :, 0].tolist()
[3000.0, 1500.0]
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.params import RockParameters
from vsikit.breakage.strength import lognormal_selection, normalised_energy_factor
from vsikit.vsi.quantile_selection import class_selection


def rock_class_selection(x_m: NDArray[np.float64], energies_j_kg: NDArray[np.float64],
                         weights: NDArray[np.float64], rock: RockParameters, *,
                         per_quantile: bool = False) -> NDArray[np.float64]:
    """One impact's selection per class ``(m, n)`` (or per quantile ``(m, n, n_e)``).

    Parameters
    ----------
    x_m:
        Representative class sizes (m), shape ``(n,)``.
    energies_j_kg, weights:
        Energy quantiles (J/kg) per tip speed and class and their weights ``(m, n, n_e)``.
    rock:
        The rock; its ``selection`` picks the model.
    per_quantile:
        Return each quantile's selection instead of the expectation over quantiles.
    """
    if rock.selection == "lognormal":
        s = lognormal_selection(np.asarray(x_m, dtype=float)[:, None], energies_j_kg,
                                rock.e50_kj_kg, rock.strength_sd, rock.strength_size_exp)
        return s if per_quantile else np.sum(weights * s, axis=-1)
    conv = rock.energy_convention
    return class_selection(x_m, energies_j_kg, weights, rock.f_mat, rock.e0_min, rock.alpha,
                           per_quantile=per_quantile, size_unit_m=conv.size_unit_m,
                           energy_unit_j_kg=conv.energy_unit_j_kg)


def progeny_energies(x_m: NDArray[np.float64], energies_j_kg: NDArray[np.float64],
                     rock: RockParameters) -> NDArray[np.float64]:
    """The energies ``(m, n, n_e)`` (J/kg) the rock's t-family is evaluated at.

    Under the log-normal strength ``E (x / x_ref)^phi``, so that ``t10`` follows
    ``E / E50(x)`` (a 10 mm particle keeps its energy); under Eq. 1 the energies as given.
    """
    if rock.selection != "lognormal":
        return energies_j_kg
    factor = normalised_energy_factor(x_m, rock.strength_size_exp)
    return np.asarray(energies_j_kg * factor[None, :, None], dtype=float)
