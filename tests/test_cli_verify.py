"""``twolink verify`` measures the model against independent references."""

from __future__ import annotations

import json

from twolink_pin.cli import main


def test_verify_reports_every_comparison_within_its_tolerance(capsys) -> None:
    assert main(["verify", "--quick", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    refs = {r["reference"] for r in rows}
    assert any("closed form" in r for r in refs) and any("sympy" in r for r in refs)
    assert any("central differences" in r for r in refs)
    for row in rows:
        limit = 1e-6 if "differences" in row["reference"] else 1e-12
        assert row["worst_relative_error"] < limit, row
        assert row["cases"] > 0
