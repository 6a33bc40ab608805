"""Report: everything the study and the ``og5`` commands write or print.

:func:`write_study` writes a computed study (``summary.json``, time series, figures,
``report.md`` and a self-contained ``report.html``) through a staging folder;
:mod:`~og5_fmi.report.figures` draws the figures, :mod:`~og5_fmi.report.markdown` builds the
report as a document (:mod:`~og5_fmi.report.document`: sections, paragraphs, tables, lists,
figures) and Table I, :mod:`~og5_fmi.report.render` renders the document through the
package's Jinja2 templates as Markdown and as HTML, and :mod:`~og5_fmi.report.console`
formats the text the commands print; :mod:`~og5_fmi.report.text` escapes user strings for
where they go (Markdown, figure text, the console);
:func:`write_sweep` writes a sweep's Pareto and heat-map figures and ``best.json``.
"""

from og5_fmi.report.console import effort_table, joint_motion_table, study_verdict
from og5_fmi.report.figures import (
    dynamics_figure,
    kinematics_figure,
    torque_speed_figure,
    utilisation_figure,
)
from og5_fmi.report.markdown import format_table1, study_document, study_markdown
from og5_fmi.report.render import html_report, markdown_report
from og5_fmi.report.study import write_study
from og5_fmi.report.sweep import heatmap_figure, pareto_figure, sweep_summary, write_sweep

__all__ = ["dynamics_figure", "effort_table", "format_table1", "heatmap_figure", "html_report",
           "joint_motion_table", "kinematics_figure", "markdown_report", "pareto_figure",
           "study_document", "study_markdown", "study_verdict", "sweep_summary",
           "torque_speed_figure", "utilisation_figure", "write_study", "write_sweep"]
