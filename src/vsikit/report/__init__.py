"""HTML reports with PNG plots (matplotlib, log-size axes)."""

from vsikit.report.html import Report, Section

__all__ = ["Report", "Section"]
