"""Reports of a run: ``results.json`` (written by the pipeline), ``index.html`` and the files
a domain adds (pictures, meshcat recordings).

The report knows no domain: the page (:mod:`~toolbox.report.html`) is built from
``results.json`` alone: its headline first (:mod:`~toolbox.report.summary`, as HTML in
:mod:`~toolbox.report.headline`; :func:`~toolbox.report.terminal.terminal_summary` is the same
as text), then its closed-loop section (:mod:`~toolbox.report.closed_loop`), figures
(:mod:`~toolbox.report.plots`) and tables (:mod:`~toolbox.report.tables`), in the words the
domain declared (:mod:`~toolbox.report.wording`);
a domain writes its own pictures and recordings and may draw them in Meshcat with
:mod:`toolbox.report.meshcat`.

``python -m toolbox.report DIR`` regenerates ``DIR/index.html`` from ``DIR/results.json``
without evaluating anything.
"""

from toolbox.report.html import render, write_report

__all__ = ["render", "write_report"]
