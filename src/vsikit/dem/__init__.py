"""DEM of the VSI on LIGGGHTS: cases, geometry, runs, collision events, analyses, energy tables.

The flow is ``case (TOML) -> run folder (STL + input script) -> engine run -> event table
(Parquet) -> analyses and energy table``. Modules: :mod:`~vsikit.dem.case` (the case model),
:mod:`~vsikit.dem.contact` (time step and contact duration), :mod:`~vsikit.dem.geometry`
(STL meshes), :mod:`~vsikit.dem.script` (input scripts), :mod:`~vsikit.dem.backend` (engines),
:mod:`~vsikit.dem.runner` (runs with progress, limits and restarts), :mod:`~vsikit.dem.events`
(dump parsing),
:mod:`~vsikit.dem.event_files`, :mod:`~vsikit.dem.bed` (the two-stage dead-bed procedure),
:mod:`~vsikit.dem.analyses` and :mod:`~vsikit.dem.energy_table`.
"""
