"""Probing FMUs with hostile values (tests/test_fmu_hardening.py): one probe sets values,
steps and checks the one rule of the FMU contract for any value, finite or not, huge or
not: either the step is OK and every output finite, or it fails with a log line and the
outputs keep finite values; the instance goes on afterwards. Each probe tallies its outcome
in the ``counts`` it is given (a Counter per test; the test module prints their sum)."""

import math
from collections import Counter

from og5_fmi.fmi.instance import FmuCallError, FmuInstance

#: Huge but finite values (and the extremes of the double range).
HUGE = (1e155, -1e155, 1e200, -1e250, 1e300, 1e308, -1e308, 1.7976931348623157e308,
        5e-324, -5e-324)


def real_variables(inst: FmuInstance, causality: str) -> list[str]:
    """Names of the scalar Real (Float64) variables of ``causality`` in an FMU (an FMI 3.0
    FMU's output arrays alias its scalars)."""
    return [v.name for v in inst.model_description.modelVariables
            if v.causality == causality and v.type in ("Real", "Float64")
            and not v.dimensions]


def fixed_parameters(inst: FmuInstance) -> bool:
    """True if the FMU's parameters can only be set before initialization."""
    return any(v.variability == "fixed" for v in inst.model_description.modelVariables
               if v.causality == "parameter")


def check_outputs_finite(inst: FmuInstance, outs: list[int]) -> list[float]:
    """The outputs ``outs``, asserted finite (the contract's rule for any input)."""
    y = inst.get_real(outs)
    assert all(map(math.isfinite, y)), f"{inst.name}: non-finite output {y}"
    return y


def probe_step(inst: FmuInstance, outs: list[int], counts: Counter,
               step: float = 1e-3) -> bool:
    """Step after values were set; True if OK. Asserts the contract's rule (see above) and
    counts the outcome in ``counts`` (tried, and ok or rejected)."""
    counts["tried"] += 1
    n_log = len(inst.log)
    try:
        inst.do_step(step)
    except FmuCallError as exc:
        new = inst.log[n_log:]
        assert any(r.status in ("Error", "Warning") and r.message for r in new), (
            f"{inst.name}: {exc.call} returned {exc.status} without a log line")
        check_outputs_finite(inst, outs)
        counts["rejected"] += 1
        return False
    check_outputs_finite(inst, outs)
    counts["ok"] += 1
    return True


def probe_start(path, start: dict, outs_names: list[str], unzip_dir, counts: Counter,
                step=1e-3) -> bool:
    """Instantiate with start values (fixed parameters) and step once; True if OK. A
    refused initialization must raise with a log line. Counted in ``counts`` as one try."""
    try:
        inst = FmuInstance(path, start_values=start, unzip_dir=unzip_dir)
    except FmuCallError as exc:
        assert any(r.status == "Error" and r.message for r in exc.log), str(exc)
        counts["tried"] += 1
        counts["rejected"] += 1
        return False
    with inst:
        return probe_step(inst, inst.refs(outs_names), counts, step)


def assert_every_probe_ended(counts: Counter) -> None:
    """Each try ended OK or refused with a log line, and something was tried."""
    assert counts["tried"] > 0 and counts["tried"] == counts["ok"] + counts["rejected"], counts


def counts_line(c: Counter) -> str:
    """One line of the tallies ``c`` (tried, rejected, ok, crashes, cycles, state blobs)."""
    return (f"FMU hostile-input probes: {c['tried']} inputs tried, {c['rejected']} rejected "
            f"cleanly, {c['ok']} OK with finite outputs, {c['crashes']} crashes; host "
            f"survival: {c['cycles']} misuse cycles, {c['blobs']} state blobs")
