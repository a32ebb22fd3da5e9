"""Reports of a run: ``results.json`` (written by the pipeline), ``index.html`` and the files
a domain adds (pictures, meshcat recordings).

``python -m toolbox.report DIR`` regenerates ``DIR/index.html`` from ``DIR/results.json``
without evaluating anything.
"""

from toolbox.report.html import render, write_report

__all__ = ["render", "write_report"]
