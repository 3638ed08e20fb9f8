"""The MISRA C:2012 deviation record of the emitted C library (beyond the paper).

One table, :data:`DEVIATIONS` (the data file ``misra_record.toml`` beside
this module): each rule or directive the generated C
(``generated/c``) deviates from by design, its category, where, why, and --
for the rules cppcheck's MISRA addon checks -- how many findings the addon
reports for the whole library. The README of ``generated/c`` renders the
table; ``tests/test_misra.py`` runs the addon and requires its findings, per
rule, to equal the recorded counts (a finding added or removed fails it, so
the record stays complete: when the emitted functions change, rerun the
addon and update the counts here with the reason).

The required rules the addon reported before (Rule 10.8, casts of composite
size expressions; Rule 5.9, one static helper name in five files) and the
advisory Rule 12.1 (arithmetic operands of comparisons and products inside
sums without parentheses) are fixed in the printer and the templates, not
recorded.
"""
import tomllib
from dataclasses import dataclass
from typing import Optional


@dataclass(frozen=True)
class Deviation:
    """One recorded deviation.

    Attributes
    ----------
    rule : str
        ``"Rule 15.5"`` or ``"Dir 4.9"``.
    category : str
        ``"advisory"`` or ``"required"``.
    where : str
        The code it concerns.
    reason : str
        Why the code deviates, one sentence.
    findings : int or None
        The number of findings of cppcheck's MISRA addon for the whole
        library; None for a directive the addon does not check.
    """
    rule: str
    category: str
    where: str
    reason: str
    findings: Optional[int] = None

    @property
    def addon_id(self):
        """The addon's id of a rule (``misra-c2012-15.5``); None for a directive."""
        if not self.rule.startswith("Rule "):
            return None
        return "misra-c2012-" + self.rule.split()[1]


def _load():
    from importlib import resources
    text = resources.files("derive.emit").joinpath("misra_record.toml").read_text("utf-8")
    return tuple(Deviation(**d) for d in tomllib.loads(text)["deviation"])


#: The record (``misra_record.toml`` beside this module), in the order the
#: README lists it.
DEVIATIONS = _load()


def addon_counts():
    """``{addon id: recorded findings}`` of the rules the addon checks."""
    return {d.addon_id: d.findings for d in DEVIATIONS if d.addon_id is not None}
