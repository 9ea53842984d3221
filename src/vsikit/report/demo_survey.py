"""Report sections of plant surveys: the reconciled balance, its tests, and unit fits."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from vsikit.report.html import Report, Section
from vsikit.report.survey_plots import adjustment_figure, reconciled_psd_figure
from vsikit.survey.result import Reconciliation

if TYPE_CHECKING:
    from vsikit.survey.fit import SurveyFit


def stream_frame(rec: Reconciliation) -> pd.DataFrame:
    """Reconciled streams: t/h with SD, % passing 4 mm and 0.063 mm, measured t/h."""
    rows = []
    sieves = rec.survey.sieves_mm
    for s in rec.network.streams:
        flow_obs, psd_obs = rec.observability[s]
        p = rec.passing_pct(s)
        row: dict[str, object] = {"stream": s,
                                  "t/h": rec.tph(s) if flow_obs else float("nan"),
                                  "SD t/h": rec.tph_sd(s) if flow_obs else float("nan")}
        for x in (4.0, 0.063):
            if x in sieves:
                row[f"% < {x:g} mm"] = p[sieves.index(x)] if psd_obs else float("nan")
        meas = [d["tph"] for d in rec.measured(s) if d["tph"] is not None]
        row["measured t/h"] = ", ".join(f"{v:.1f}" for v in meas) or "-"
        row["determined"] = "yes" if flow_obs and psd_obs else "no"
        rows.append(row)
    return pd.DataFrame(rows)


def gross_error_frame(rec: Reconciliation) -> pd.DataFrame:
    """Gross-error tests of every measurement block."""
    return pd.DataFrame([{"sample": t.sample, "measures": t.kind, "statistic": t.statistic,
                          "dof": t.dof, "p-value": t.p_value,
                          "flagged": "yes" if t.sample in rec.flagged else ""}
                         for t in rec.sample_tests.values()])


def add_reconciliation_section(rep: Report, rec: Reconciliation, key: str) -> Section:
    """A section: the chi-square test, flagged samples, streams, PSD and adjustment plots."""
    sv = rec.survey
    sec = rep.section(f"Survey: {sv.name}")
    if sv.synthetic:
        sec.note("Synthetic survey: the samples were drawn from a simulated plant with the "
                 "stated error model; they are not measurements.")
    verdict = "passes" if rec.p_value >= sv.alpha else "fails"
    sec.paragraph(f"Reconciled on plant '{sv.flowsheet.name}' with {len(sv.samples)} samples "
                  f"and {sv.n_classes} size classes. Largest node imbalance "
                  f"{rec.max_node_imbalance:.1e} of the feed ({rec.feed_tph:.1f} t/h). "
                  f"Chi-square {rec.chi2:.2f} on {rec.dof} degrees of freedom (p = "
                  f"{rec.p_value:.3g}): the survey {verdict} the test at alpha = {sv.alpha:g}. "
                  "Flagged samples (gross errors): " + (", ".join(rec.flagged) or "none") + ".")
    unobs = rec.unobservable()
    if unobs:
        sec.note("Not determined by this survey: " + ", ".join(unobs))
    sec.table(stream_frame(rec), float_format="{:.2f}", caption="Reconciled streams")
    sec.table(gross_error_frame(rec), float_format="{:.3g}", caption="Gross-error tests")
    splits = rec.split_fractions()
    if splits:
        sec.paragraph("Reconciled splitter fractions: " + "; ".join(
            f"{k}: " + ", ".join(f"{f:.3f} ± {s:.3f}" for f, s in zip(*v, strict=True))
            for k, v in splits.items()) + ".")
    sec.figure(reconciled_psd_figure(rec), f"{key}_psds")
    sec.figure(adjustment_figure(rec), f"{key}_adjustments")
    return sec


def add_fit_section(rep: Report, fit: SurveyFit, key: str) -> Section:
    """A section: fitted unit parameters with standard errors, and the fitted plant's check."""
    sec = rep.section(f"Unit fits: {fit.reconciliation.survey.name}")
    sec.table(fit.parameter_frame(), float_format="{:.4g}",
              caption="Fitted parameters (90 % interval = value ± 1.645 SE)")
    chk = fit.check
    sec.paragraph(f"The fitted plant, solved from the reconciled feed, reproduces the "
                  f"reconciled streams within {chk['max_tph_dev_pct_of_feed']:.2f} % of the "
                  f"feed in flow and {chk['max_passing_dev_pct']:.2f} %-points in % passing "
                  f"(stated tolerance: {chk['tolerance_tph_pct']:g} % and "
                  f"{chk['tolerance_passing_pct']:g} %-points; "
                  f"{'within' if chk['within_tolerance'] else 'NOT within'}), at most "
                  f"{max(chk['max_tph_dev_sd'], chk['max_passing_dev_sd']):.2f} standard "
                  f"deviations of the reconciled values (limit {chk['consistent_sd']:g}): "
                  + ("consistent with the survey." if chk["consistent"] else
                     "the fitted plant misfits the survey."))
    for msg in fit.messages:
        sec.note(msg)
    return sec


def write_survey_report(rec: Reconciliation, out_dir: str | Path,
                        fit: SurveyFit | None = None) -> Path:
    """Write a one-survey HTML report into ``out_dir``; return the HTML path."""
    rep = Report(f"vsikit survey report: {rec.survey.name}")
    add_reconciliation_section(rep, rec, "survey")
    if fit is not None:
        add_fit_section(rep, fit, "survey")
    return rep.write(out_dir)


def add_survey_section(rep: Report, examples: Path, log: Callable[[str], None]) -> None:
    """Demo: reconcile every example survey and fit its units."""
    from vsikit.survey import load_survey, reconcile
    from vsikit.survey.fit import fit_survey

    for path in sorted((examples / "surveys").glob("*.toml")):
        rec = reconcile(load_survey(path))
        log(f"demo: survey {path.name}: chi2 {rec.chi2:.1f} on {rec.dof} dof, flagged "
            f"{list(rec.flagged) or 'none'}")
        add_reconciliation_section(rep, rec, path.stem)
        fit = fit_survey(rec)
        log(f"demo: survey {path.name}: fitted {len(fit.units)} units")
        add_fit_section(rep, fit, path.stem)
