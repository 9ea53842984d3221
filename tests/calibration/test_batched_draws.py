"""The derived quantities' posterior draws evaluated as one array (identify.fn_batch) give
what the draw-by-draw evaluation gives."""

from __future__ import annotations

from pathlib import Path
from unittest.mock import patch

import numpy as np

from vsikit.calibration import Calibrator, identify, load_site, split_cuts
from vsikit.calibration.identify import breakage_quantities, selections_of_draws

SITE = Path(__file__).resolve().parents[2] / "examples" / "sites" / "diabase_one_feed" / \
    "site.toml"


def test_batched_draws_are_the_one_by_one_draws() -> None:
    site = load_site(SITE)
    train, _ = split_cuts(site.cuts, site.train_tip_speeds_m_s)
    cal = Calibrator(appearance="cubic", selection="eq1", seed=0)
    prob = cal.problem(train)
    z = prob.space.start_z()
    d = z.size
    rng = np.random.default_rng(1)
    zs = z + rng.normal(0.0, 0.2, (50, d))
    for cut in train:
        one = np.array([prob.crusher(prob.space.values(zz), cut.rotor_radius_m)
                        .selections(prob.grid, [cut.tip_speed_m_s])[0][0] for zz in zs])
        assert np.max(np.abs(selections_of_draws(prob, zs, cut) - one)) < 1e-15
    cov = np.diag(np.full(d, 0.05))
    tau = np.full(d, 0.5)
    batched = breakage_quantities(prob, z, cov, tau)
    plain_dq = identify.derived_quantity

    def one_by_one(*args, fn_batch=None, **kw):  # type: ignore[no-untyped-def]
        return plain_dq(*args, **kw)

    with patch.object(identify, "derived_quantity", one_by_one):
        plain = breakage_quantities(prob, z, cov, tau)
    assert len(batched) == len(plain) >= 3
    for a, b in zip(batched, plain, strict=True):
        assert a.name == b.name
        assert abs(a.value - b.value) <= 1e-12 * abs(b.value)
        assert np.allclose(a.interval, b.interval, rtol=1e-12, atol=0.0)
        assert abs(a.shrinkage - b.shrinkage) <= 1e-9
