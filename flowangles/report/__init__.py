"""The full calibration report: the result files of a campaign gathered into one document.

The report reads **only files** (design.md): the results of the contract, found in the
results folder (and, for the tower flyby, in the flyby folder),

=========================  =========================  ===============
file                       written by                 section
=========================  =========================  ===============
``flybys.csv``             ``flyby process``          tower flyby
``position_error.json``    ``flyby static``           tower flyby
``estimates.json``         ``flowangles calibrate``   flow angles
``windbox.json``           ``flowangles windbox``     wind box (or airspeed and wind)
``diagnosis.json``         ``flowangles diagnose``    diagnosis
=========================  =========================  ===============

plus the campaign (``campaign.toml`` and its flight data) and the site (``site.toml``), each
read back into its objects (:mod:`flowangles.calibration.estimates_file`,
:mod:`flowangles.windbox.results_file`, :mod:`flowangles.diagnosis.results_file`,
:mod:`flyby.static.position_error_file`). Optional inputs, used when present:

* ``fit_timehistories.npz`` beside ``estimates.json`` and ``windbox_timehistories.npz``
  beside ``windbox.json``: measured and model time histories, read into one type,
  :class:`~flowangles.calibration.fit_histories.FitHistories` (also named
  :data:`TimeHistories` here; see :data:`~flowangles.timehistories.TIMEHISTORY_KEYS` and
  :func:`write_timehistories`), for the figures of measured against estimated signals;
* a photograph with its detections drawn in: the first (sorted) ``*overlay*.png`` or
  ``*detections*.png`` in the flyby results folder or its ``overlays/`` subfolder.

A section whose result file is absent is listed as *not run*, with the command that makes
it; nothing is invented. The rooms of the package:

* :mod:`~flowangles.report.inputs` reads and checks what the report uses;
* :mod:`~flowangles.report.document` the report's types (sections, tables, figures);
* :mod:`~flowangles.report.sections` the shared context, the test programme and the tower
  flyby; :mod:`~flowangles.report.flow_sections` flow angles, wind box and diagnosis;
  :mod:`~flowangles.report.airspeed` the airspeed-only wind box; :mod:`~flowangles.report.
  answers` the summary page; :mod:`~flowangles.report.summary` conclusions and
  reproducibility; :mod:`~flowangles.report.plots` the figures;
* :mod:`~flowangles.report.render_html`, :mod:`~flowangles.report.render_pdf` the two
  renderings; :mod:`~flowangles.report.build` puts it together.
"""

from flowangles.report.build import build_report, collect_report
from flowangles.report.document import FigureSpec, InputFile, Report, Section, Table
from flowangles.report.inputs import (
    OPTIONAL_CHANNELS,
    OPTIONAL_FILES,
    RESULT_FILES,
    ReportInputs,
    read_photo,
    read_report_inputs,
    sha256_of,
)
from flowangles.timehistories import (
    TIMEHISTORY_KEYS,
    TimeHistories,
    read_timehistories,
    write_timehistories,
)

__all__ = [
    "OPTIONAL_CHANNELS",
    "OPTIONAL_FILES",
    "RESULT_FILES",
    "TIMEHISTORY_KEYS",
    "FigureSpec",
    "InputFile",
    "Report",
    "ReportInputs",
    "Section",
    "Table",
    "TimeHistories",
    "build_report",
    "collect_report",
    "read_photo",
    "read_report_inputs",
    "read_timehistories",
    "sha256_of",
    "write_timehistories",
]
