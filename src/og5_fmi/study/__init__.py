"""The study: closed-loop drive sizing of the Orthoglide 5-axis, computed (``og5 study``).

:func:`load_config` reads and checks a study TOML (:mod:`~og5_fmi.study.config`),
:func:`prepare` loads and checks every input, :func:`run_study` runs the co-simulations,
the sizing, the motor selection and its closed-loop verification and the monolithic
reference, and returns a :class:`StudyResult` holding everything, including the
``summary.json`` document (:mod:`~og5_fmi.study.summary`). Nothing here writes files: the
report layer (:func:`og5_fmi.report.write_study`) does. How sure the verdict is: the draws
of every uncertain data value (:func:`run_draws`, :mod:`~og5_fmi.study.uncertainty`) and
what they say (:func:`set_uncertainty`, :mod:`~og5_fmi.study.confidence`).
"""

from og5_fmi.study.axes import failure_drivers, families, select_axes, size_axes, transmission
from og5_fmi.study.candidates import (
    VerificationError,
    Verified,
    select_closed_loop_axes,
    verify_selection,
)
from og5_fmi.study.confidence import set_uncertainty, uncertainty_summary
from og5_fmi.study.config import (
    CASE_SCHEMA,
    CaseConfig,
    StudyConfig,
    StudyConfigError,
    config_from_dict,
    default_config,
    load_config,
)
from og5_fmi.study.prepare import REPORT_SAMPLES, Prepared, check_trajectory, prepare
from og5_fmi.study.progress import Progress
from og5_fmi.study.result import CaseResult, StudyResult
from og5_fmi.study.run import prepare_draws, run_study
from og5_fmi.study.summary import SCHEMA, compare_runs, figure_paths, study_summary
from og5_fmi.study.uncertainty import DrawInputs, DrawResults, MotorSetUnderTest, run_draws

__all__ = ["CASE_SCHEMA", "CaseConfig", "CaseResult", "DrawInputs", "DrawResults",
           "MotorSetUnderTest", "Prepared", "Progress", "REPORT_SAMPLES", "SCHEMA", "StudyConfig",
           "StudyConfigError", "StudyResult", "VerificationError", "Verified", "check_trajectory",
           "compare_runs", "config_from_dict", "default_config", "failure_drivers", "families",
           "figure_paths", "load_config", "prepare", "prepare_draws", "run_draws", "run_study",
           "select_axes", "select_closed_loop_axes", "set_uncertainty", "size_axes",
           "study_summary", "transmission", "uncertainty_summary", "verify_selection"]
