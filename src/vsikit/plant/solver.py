"""Sequential-modular steady-state solver with Wegstein-accelerated tear iteration.

Each iteration runs every unit once in calculation order, with the tear streams taken
from the current estimate ``x``; the tear streams the pass computes are ``g(x)``. The
estimate moves by plain substitution (``x <- g(x)``) or by Wegstein's bounded secant
step per class (``x <- q x + (1 - q) g(x)``, ``q = s / (s - 1)``, ``s`` the secant slope)
until both the mass flow and the PSD of every tear stream stop changing.

A loop that cannot close shows itself as a size class that returns in full (secant
slope 1, growing) or as a circulating load above ``max_circulating_load`` times the
fresh feed; the result then says not converged and names the growing stream.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.plant.flowsheet import Connection, Flowsheet
from vsikit.plant.results import PlantResult, StreamResult, UnitResult
from vsikit.plant.stream import Stream
from vsikit.plant.tears import RecycleStructure
from vsikit.plant.units.base import UnitOutput

#: Consecutive iterations a class must return in full (slope 1, growing) to be reported.
STUCK_ITERATIONS = 5


@dataclass
class _Pass:
    streams: dict[Connection, Stream]
    outputs: dict[str, UnitOutput]
    feeds: dict[str, Stream]


#: A unit's output and the total of its inlets, as one pass computed them.
_Ran = tuple[UnitOutput, Stream]


def _run_pass(fs: Flowsheet, rs: RecycleStructure, tear_values: Mapping[Connection, Stream],
              fixed: Mapping[str, _Ran] | None = None) -> _Pass:
    """Run every unit once in calculation order; units in ``fixed`` are not run again
    (their output is reused)."""
    grid = fs.grid
    streams: dict[Connection, Stream] = {}
    outputs: dict[str, UnitOutput] = {}
    feeds: dict[str, Stream] = {}
    for name in rs.order:
        unit = fs.units[name]
        ran = fixed.get(name) if fixed else None
        if ran is None:
            ins: dict[str, Stream] = {}
            for c in fs.inlets(name):
                ins[c.dst_port] = tear_values[c] if c in tear_values else streams[c]
            ran = (unit.run(ins, grid), unit.inlet_total(ins, grid))
        out = outputs[name] = ran[0]
        feeds[name] = ran[1]
        for c in fs.outlets(name):
            streams[c] = out.streams[c.src_port]
    return _Pass(streams, outputs, feeds)


def _beyond_tears(fs: Flowsheet, rs: RecycleStructure) -> set[str]:
    """Units a tear stream reaches (downstream of one); the others see the same inlets
    on every pass and, being pure functions of them, give the same outputs."""
    reached: set[str] = set()
    todo = [c.dst for c in rs.tears]
    while todo:
        name = todo.pop()
        if name not in reached:
            reached.add(name)
            todo.extend(c.dst for c in fs.outlets(name))
    return reached


def _as_array(streams: list[Stream]) -> NDArray[np.float64]:
    if not streams:
        return np.zeros((0, 0))
    return np.array([np.append(s.class_tph, s.water_tph) for s in streams])


def _feed_outputs(fs: Flowsheet) -> dict[str, _Ran]:
    """The feed units' outputs (they have no inlets)."""
    return {n: (fs.units[n].run({}, fs.grid), fs.units[n].inlet_total({}, fs.grid))
            for n in fs.feed_units}


def _fresh_feed_tph(feeds: Mapping[str, _Ran]) -> float:
    return sum((sum(s.tph for s in out.streams.values()) for out, _ in feeds.values()), 0.0)


def solve(fs: Flowsheet, *, method: str | None = None,
          start: PlantResult | None = None) -> PlantResult:
    """Solve the flowsheet's steady-state mass balance.

    Parameters
    ----------
    fs:
        A validated flowsheet.
    method:
        ``"wegstein"`` or ``"substitution"``; default: the flowsheet's solver options.
    start:
        A converged result of the same plant at nearby settings: its tear streams are
        the first estimate (a warm start; an optimiser's neighbouring candidates close
        in fewer passes). The answer is the same to the solver's tolerances
        (``fs.solver``); without it the tears start empty.

    Returns
    -------
    PlantResult
        Never raises for non-convergence: ``converged`` and ``message`` say what happened.

    Examples
    --------
    >>> from vsikit.plant.units import FeedSource, Junction, Product, Screen, ConeCrusher
    >>> fs = Flowsheet.build(
    ...     [FeedSource(name="feed", rate_tph=100, x63_mm=20, rr_n=1.2), Junction(name="mix"),
    ...      Screen(name="scr", apertures_mm=(16.0,)), ConeCrusher(name="cone", css_mm=12),
    ...      Product(name="prod")],
    ...     ["feed.out -> mix.in1", "mix.out -> scr.feed", "scr.over -> cone.feed",
    ...      "cone.product -> mix.in2", "scr.under -> prod.feed"])
    >>> res = solve(fs)
    >>> res.converged, round(res.products["prod"].tph, 6), res.mass_balance_error < 1e-9
    (True, 100.0, True)
    """
    t0 = time.perf_counter()
    opts = fs.solver
    meth = method or opts.method
    rs = fs.recycle
    grid = fs.grid
    n = grid.n_classes
    fixed = _feed_outputs(fs)
    fresh = _fresh_feed_tph(fixed)
    beyond = _beyond_tears(fs, rs)
    scale = max(fresh, 1e-12)
    tears = list(rs.tears)
    x = _start(tears, n, start)
    x_prev: NDArray[np.float64] | None = None
    g_prev: NDArray[np.float64] | None = None
    stuck = np.zeros((len(tears), n), dtype=int)
    residuals: list[float] = []
    converged = False
    message = ""
    growing: Connection | None = None
    it = 0
    for it in range(1, opts.max_iterations + 1):
        tear_values = {c: Stream.trusted(grid, x[k, :n].copy(), x[k, n])
                       for k, c in enumerate(tears)}
        ps = _run_pass(fs, rs, tear_values, fixed)
        if it == 1:
            fixed.update((u, (ps.outputs[u], ps.feeds[u])) for u in rs.order if u not in beyond)
        if not tears:
            converged, message = True, "no recycle loops: solved in one pass"
            break
        gx = _as_array([ps.streams[c] for c in tears])
        diff = gx - x
        flow_err = float(np.max(np.abs(diff[:, :n].sum(axis=1)))) / scale
        water_err = float(np.max(np.abs(diff[:, n]))) / scale  # moisture closes too
        psd_err = _psd_change(x[:, :n], gx[:, :n], scale)
        residuals.append(max(flow_err, psd_err, water_err))
        if flow_err <= opts.tolerance and psd_err <= opts.psd_tolerance and \
                water_err <= opts.tolerance and \
                float(np.max(np.abs(diff[:, :n]))) / scale <= opts.tolerance:
            converged = True
            message = f"converged: tear streams changed by {flow_err:.1e} of the fresh feed"
            x = gx
            break
        # --- does a loop fail to close?
        loads = gx[:, :n].sum(axis=1)
        if np.any(loads > opts.max_circulating_load * scale):
            k = int(np.argmax(loads))
            growing = tears[k]
            message = _unreachable(rs, growing, loads[k], fresh, it,
                                   f"above {opts.max_circulating_load:g} x the fresh feed")
            break
        if x_prev is not None and g_prev is not None:
            dx = x[:, :n] - x_prev[:, :n]
            dg = gx[:, :n] - g_prev[:, :n]
            with np.errstate(divide="ignore", invalid="ignore"):
                slope = np.where(np.abs(dx) > 1e-9 * scale, dg / dx, 0.0)
            full_return = (np.abs(slope - 1.0) < 1e-6) & (diff[:, :n] > 1e-9 * scale)
            stuck = np.where(full_return, stuck + 1, 0)
            if np.any(stuck >= STUCK_ITERATIONS):
                kk, i = np.unravel_index(int(np.argmax(stuck)), stuck.shape)
                growing = tears[int(kk)]
                size = f"{grid.lower_mm[i]:g}-{grid.upper_mm[i]:g} mm"
                message = _unreachable(rs, growing, loads[int(kk)], fresh, it,
                                       f"all of the {size} material returns and nothing of "
                                       "that size leaves the loop")
                break
        x_new = _wegstein(x, gx, x_prev, g_prev, opts.q_min, opts.q_max) \
            if meth == "wegstein" else gx
        x_prev, g_prev = x, gx
        x = np.maximum(x_new, 0.0)
    else:
        k = int(np.argmax(np.abs(x[:, :n].sum(axis=1) - (g_prev[:, :n].sum(axis=1)
                                                         if g_prev is not None else 0.0))))
        growing = tears[k] if tears else None
        message = (f"iteration limit ({opts.max_iterations}) reached: last change "
                   f"{residuals[-1]:.1e} of the fresh feed, largest in stream "
                   f"'{growing.stream_name if growing else '-'}'")
    if not converged:
        ps = _run_pass(fs, rs, {c: Stream(grid, x[k, :n], x[k, n])
                                for k, c in enumerate(tears)}, fixed)
    return _result(fs, rs, ps, converged, message, it, meth, fresh, residuals,
                   time.perf_counter() - t0, growing)


def _start(tears: list[Connection], n: int, start: PlantResult | None) -> NDArray[np.float64]:
    """The first estimate of the tear streams: ``start``'s (when it is a converged result
    with the same tears on a grid of ``n`` classes) or zeros."""
    x = np.zeros((len(tears), n + 1))
    if start is None or not start.converged:
        return x
    for k, c in enumerate(tears):
        sr = start.streams.get(c.stream_name)
        if sr is None or sr.stream.class_tph.shape != (n,):
            return np.zeros((len(tears), n + 1))
        x[k, :n] = sr.stream.class_tph
        x[k, n] = sr.stream.water_tph
    return x


def _psd_change(x: NDArray[np.float64], g: NDArray[np.float64], scale: float) -> float:
    qx = x.sum(axis=1, keepdims=True)
    qg = g.sum(axis=1, keepdims=True)
    live = (qx[:, 0] > 1e-9 * scale) & (qg[:, 0] > 1e-9 * scale)
    if live.all():  # the usual case: no selection needed
        return float(np.max(np.abs(x / qx - g / qg)))
    if not np.any(live):
        return 0.0 if np.allclose(qx, qg, atol=1e-9 * scale) else 1.0
    return float(np.max(np.abs(x[live] / qx[live] - g[live] / qg[live])))


def _wegstein(x: NDArray[np.float64], gx: NDArray[np.float64], x_prev: NDArray[np.float64] | None,
              g_prev: NDArray[np.float64] | None, q_min: float, q_max: float
              ) -> NDArray[np.float64]:
    if x_prev is None or g_prev is None:
        return gx
    dx = x - x_prev
    dg = gx - g_prev
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(dx) > 1e-14, dg / dx, 0.0)
        q = np.where(np.abs(s - 1.0) > 1e-12, s / (s - 1.0), q_min)
    q[np.isnan(q)] = 0.0  # (infinite q is clipped to the bounds below)
    q = np.clip(q, q_min, q_max)
    return q * x + (1.0 - q) * gx


def _unreachable(rs: RecycleStructure, tear: Connection, load: float, fresh: float, it: int,
                 why: str) -> str:
    loop = rs.loop_of(tear)
    route = " -> ".join((*loop, loop[0])) if loop else str(tear)
    ratio = load / fresh if fresh > 0 else float("inf")
    return (f"unreachable: the circulating load in stream '{tear.stream_name}' grows without "
            f"bound ({load:.4g} t/h, {ratio:.3g} x the fresh feed, after {it} iterations): "
            f"{why}; loop {route}")


def _circuit_load(fs: Flowsheet, rs: RecycleStructure, ps: _Pass, tear: Connection) -> float:
    """Recycle as % of the new feed to its circuit (streams entering the loop from outside)."""
    loop = set(rs.loop_of(tear)) or {tear.src, tear.dst}
    new_feed = sum(s.tph for c, s in ps.streams.items() if c.dst in loop and c.src not in loop)
    return 100.0 * ps.streams[tear].tph / new_feed if new_feed > 0 else float("nan")


def _result(fs: Flowsheet, rs: RecycleStructure, ps: _Pass, converged: bool, message: str,
            it: int, meth: str, fresh: float, residuals: list[float], elapsed: float,
            growing: Connection | None) -> PlantResult:
    streams = {c.stream_name: StreamResult(c.stream_name, f"{c.src}.{c.src_port}",
                                           f"{c.dst}.{c.dst_port}", ps.streams[c])
               for c in fs.connections}
    units: dict[str, UnitResult] = {}
    warnings: list[str] = []
    violations: dict[str, float] = {}
    checks: dict[str, Any] = {}
    for name in fs.units:
        u = fs.units[name]
        out = ps.outputs[name]
        report = getattr(u, "report", None)
        check = getattr(u, "check", None) if not u.output_ports() else None
        if check is not None:  # a product's spec rows, for its report and the result
            checks[name] = check(ps.feeds[name])
        if report is not None:  # end-of-solve checks (product specs, belt samples, VSI model)
            extra = report(ps.feeds[name]) if check is None else \
                report(ps.feeds[name], rows=checks[name])
            out = UnitOutput(out.streams, out.power_kw, out.load_ratio,
                             {**out.info, **extra.info}, out.warnings + extra.warnings)
        q_out = sum(s.tph for s in out.streams.values())
        q_in = ps.feeds[name].tph if u.input_ports else q_out
        if not u.output_ports():
            q_out = q_in
        err = abs(q_in - q_out) / q_in if q_in > 0 else 0.0
        units[name] = UnitResult(name, u.type_name, q_in, q_out, out.power_kw, err,
                                 out.load_ratio, dict(out.info))
        warnings.extend(out.warnings)
        if out.load_ratio is not None and out.load_ratio > 1.0:
            violations[name] = out.load_ratio
    products = {}
    for name in fs.product_units:
        conns = fs.inlets(name)
        if len(conns) == 1:
            products[name] = streams[conns[0].stream_name]
        else:
            total = ps.feeds[name]
            products[name] = StreamResult(f"{name} (feed)", "+".join(str(c) for c in conns),
                                          f"{name}.feed", total)
    out_tph = sum(p.tph for p in products.values())
    balance = abs(fresh - out_tph) / fresh if fresh > 0 else 0.0
    circ = {c.stream_name: 100.0 * ps.streams[c].tph / fresh if fresh > 0 else float("nan")
            for c in rs.tears}
    circuit = {c.stream_name: _circuit_load(fs, rs, ps, c) for c in rs.tears}
    for name, load in circ.items():
        if converged and load > 1000.0:
            warnings.append(f"circulating load in '{name}' is {load:.0f} % of the fresh feed")
    return PlantResult(
        plant=fs.name, converged=converged, message=message, iterations=it, method=meth,
        mass_balance_error=balance, fresh_feed_tph=fresh, streams=streams, units=units,
        products=products, tear_streams=[c.stream_name for c in rs.tears],
        circulating_loads=circ, circuit_loads=circuit, product_checks=checks, warnings=warnings,
        capacity_violations=violations, residuals=residuals, solve_time_s=elapsed,
        growing_stream=growing.stream_name if growing else None)
