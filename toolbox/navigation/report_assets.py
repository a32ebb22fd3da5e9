"""What the rover adds to a report: terrain pictures, closed-loop runs drawn on a map, the
trajectories chosen from one state and (if the scenario asks for recordings) a meshcat replay
of one run (main process; see :class:`toolbox.domain.ReportContext`)."""

from __future__ import annotations

from collections.abc import Mapping

from toolbox.domain import ReportContext
from toolbox.navigation.pictures import navigation_pictures


def report_assets(domain, context: ReportContext, results: Mapping) -> list[dict]:
    assets = navigation_pictures(domain, context, results.get("closed_loop"))
    if context.n_recordings > 0:
        from toolbox.navigation.recording import rover_recording  # Meshcat: only when asked

        assets.extend(rover_recording(domain, context, results["sizes"]["slots"]))
    return assets
