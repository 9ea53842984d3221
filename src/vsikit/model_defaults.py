"""The breakage models a calibration uses unless told otherwise, for every front end.

A module of constants with no imports, so that a command line or a web form can show the
defaults without loading the calibrator. :mod:`vsikit.calibration` (the
:class:`~vsikit.calibration.Calibrator`), :func:`vsikit.jobs.calibrate.calibrate_site`,
``vsikit calibrate`` and the app's calibrate page all take them from here.

>>> DEFAULT_APPEARANCE, DEFAULT_SELECTION
('vsi', 'lognormal')
"""

#: The default progeny model: the rock's own t-family per impact energy with surface
#: breakage of the particles that do not break in body, whose fine end the cuts' fines set
#: (thesis Eq. 2's cubic, ``"cubic"``, sends well under 1 % of a parent below 0.063 mm).
DEFAULT_APPEARANCE = "vsi"
#: The default selection model: the log-normal strength per size (the energy that breaks
#: half of 10 mm particles, its spread, a size exponent), whose parameters two-speed cuts
#: fix or the rock type holds and says so (thesis Eq. 1 is ``"eq1"``).
DEFAULT_SELECTION = "lognormal"
