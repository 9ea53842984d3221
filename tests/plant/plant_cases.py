"""Shared cases of the plant tests: example paths and a small closed circuit."""

from __future__ import annotations

from pathlib import Path

from vsikit.plant import Flowsheet
from vsikit.plant.units import ConeCrusher, FeedSource, Junction, Product, Screen

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "plants"
SAND_PLANT = EXAMPLES / "vsi_sand_plant.toml"
HARD_ROCK_PLANT = EXAMPLES / "hard_rock_plant.toml"


def cone_circuit(css_mm: float = 12.0, aperture_mm: float = 16.0,
                 max_iterations: int = 300) -> Flowsheet:
    """Feed -> junction -> screen; oversize -> cone -> back to the junction."""
    from vsikit.plant import SolverOptions

    return Flowsheet.build(
        [FeedSource(name="feed", rate_tph=100.0, x63_mm=12.0, rr_n=1.2),
         Junction(name="mix"), Screen(name="screen", apertures_mm=(aperture_mm,)),
         ConeCrusher(name="cone", css_mm=css_mm), Product(name="product")],
        ["feed.out -> mix.in1", "mix.out -> screen.feed", "screen.over -> cone.feed",
         "cone.product -> mix.in2", "screen.under -> product.feed"],
        solver=SolverOptions(max_iterations=max_iterations), name="cone circuit")
