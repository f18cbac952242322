"""The cross-machine comparison accepts last-digit differences and nothing more."""

import pytest

from .same_numbers import assert_same_csv, assert_same_json_lines, assert_same_numbers


def test_last_digit_differences_of_a_refit_are_equal():
    # the refit on a CPU without AVX-512 against the shipped model, digits as seen
    assert_same_numbers({"cov": [[0.00034934389230224214]]}, {"cov": [[0.0003493438923022426]]})
    assert_same_numbers({"x": "1e-3"}, {"x": 0.001})  # PyYAML reads 1e-3 as a string


@pytest.mark.parametrize(
    ("actual", "expected"),
    [
        ({"cov": [[0.000349343892]]}, {"cov": [[0.000349343893]]}),  # a real change in the 10th digit
        ({"a": 1.0}, {"b": 1.0}),
        ({"a": [1.0, 2.0]}, {"a": [1.0]}),
        ({"a": "left"}, {"a": "right"}),
        ({"a": True}, {"a": 1.0}),
        ({"a": 0.0}, {"a": 1e-9}),
    ],
)
def test_real_differences_are_caught(actual, expected):
    with pytest.raises(AssertionError):
        assert_same_numbers(actual, expected)


def test_json_lines_and_csv_compare_cell_by_cell():
    assert_same_json_lines('{"x": 0.1}\n{"x": 2}\n', '{"x": 0.10000000000000002}\n{"x": 2.0}\n')
    with pytest.raises(AssertionError):
        assert_same_json_lines('{"x": 0.1}\n', '{"x": 0.1}\n{"x": 2}\n')
    assert_same_csv("model,accuracy\nSM,0.5800000000000001\n", "model,accuracy\nSM,0.58\n")
    with pytest.raises(AssertionError):
        assert_same_csv("model,accuracy\nSM,0.59\n", "model,accuracy\nSM,0.58\n")
