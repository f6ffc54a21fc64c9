"""Numbers given as text: decimals and small expressions with pi, nothing else."""

from __future__ import annotations

import math

import pytest

from twolink_pin import ParameterError
from twolink_pin.numbers import parse_number


@pytest.mark.parametrize(
    ("text", "value"),
    [("0.5", 0.5), ("-1e-3", -1e-3), ("pi", math.pi), ("-pi/2", -math.pi / 2), ("3*pi/4", 3 * math.pi / 4),
     ("2*pi+0.1", 2 * math.pi + 0.1), (" 7 ", 7.0), ("(1+2)*3", 9.0)],
)
def test_decimals_and_pi_expressions(text: str, value: float) -> None:
    assert parse_number(text, "x") == value


@pytest.mark.parametrize(
    ("text", "pattern"),
    [("up", "is not a number"), ("", "is not a number"), ("__import__('os')", "use digits, pi"),
     ("2**10", "use digits, pi"), ("e", "use digits, pi"), ("1/0", "divides by zero"), ("inf", "is not finite"),
     ("1e999", "is not finite"), ("9" * 400, "longer than 200 characters"), ("nan", "is not finite"),
     ("True", "use digits, pi")],
)
def test_anything_else_is_refused_with_the_name(text: str, pattern: str) -> None:
    with pytest.raises(ParameterError, match=pattern):
        parse_number(text, "q1")


def test_cli_springs_accept_pi(capsys) -> None:
    from twolink_pin.cli import main

    assert main(["info", "paper", "--json", "--spring", "joint1=40:pi/2"]) == 0
    assert '"rest_angle": 1.5707963267948966' in capsys.readouterr().out
