"""The result of one validation case: a computed quantity against its reference and tolerance."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class CaseResult:
    """One checked quantity of a validation case.

    ``passed`` is the verdict (``pass`` is a Python keyword, so the attribute cannot carry that
    name; :meth:`as_dict` writes it under the key ``"pass"``). ``error`` is in whatever measure the
    case defines (relative or absolute) and ``tolerance`` in the same measure; ``note`` says which.
    """

    name: str
    quantity: str
    value: float
    reference: float
    error: float
    tolerance: float
    passed: bool
    note: str = ""

    def as_dict(self) -> dict:
        """JSON-ready mapping; non-finite numbers become None (JSON has no NaN or infinity)."""
        def num(v):
            try:
                f = float(v)
            except (TypeError, ValueError):
                return v
            return f if math.isfinite(f) else None

        return {"name": self.name, "quantity": self.quantity, "value": num(self.value),
                "reference": num(self.reference), "error": num(self.error),
                "tolerance": num(self.tolerance), "pass": bool(self.passed), "note": self.note}
