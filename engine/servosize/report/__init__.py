"""servosize.report: the design-review PDF (``render_report``), figures and the asset-only fetcher."""

from servosize.report.render import AssetFetcher, AssetRefused, ReportTimings, build_html, render_report

__all__ = ["AssetFetcher", "AssetRefused", "ReportTimings", "build_html", "render_report"]
