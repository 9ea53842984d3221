"""Size grids, particle size distributions, resampling, Pxx and size-curve fits."""

from vsikit.psd.distribution import PSD
from vsikit.psd.fitting import (
    GatesGaudinSchuhmann,
    RosinRammler,
    fit_gates_gaudin_schuhmann,
    fit_rosin_rammler,
)
from vsikit.psd.grid import DEFAULT_SIEVES_MM, FILLER_SIZE_MM, SizeGrid, as_grid
from vsikit.psd.io import read_psd, read_psd_csv, read_psd_excel, write_psd_csv
from vsikit.psd.resample import (
    OversizeWarning,
    fraction_below,
    pxx_mm,
    resample_passing,
    validate_passing,
)

__all__ = [
    "DEFAULT_SIEVES_MM", "FILLER_SIZE_MM", "PSD", "GatesGaudinSchuhmann", "OversizeWarning",
    "RosinRammler", "SizeGrid", "as_grid", "fit_gates_gaudin_schuhmann", "fit_rosin_rammler",
    "fraction_below", "pxx_mm", "read_psd", "read_psd_csv", "read_psd_excel",
    "resample_passing", "validate_passing", "write_psd_csv",
]
