"""BallbotParams: Table 3.3, validation naming the field, TOML files."""

import dataclasses

import pytest

from ballbot.model import DEFAULT_DAMPING, BallbotParams, ParameterError


def test_thesis_table_3_3(params):
    assert (params.m_b, params.m_r, params.I_r, params.l, params.r) == (
        51.66,
        2.44,
        0.018,
        0.69,
        0.106,
    )
    assert params.I_b == (12.59, 12.48, 0.66)
    assert params.g == 9.81
    assert params.D_v == DEFAULT_DAMPING == 0.5  # erratum E6


def test_replace_works_and_revalidates(params):
    p = dataclasses.replace(params, D_v=3.68)
    assert p.D_v == 3.68 and p.m_b == params.m_b
    with pytest.raises(ParameterError, match="m_b"):
        dataclasses.replace(params, m_b=-1.0)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("m_b", 0.0, "m_b must be positive"),
        ("m_r", -2.0, "m_r must be positive"),
        ("l", float("nan"), "l must be finite"),
        ("r", float("inf"), "r must be finite"),
        ("I_r", "heavy", "I_r must be a number"),
        ("D_v", -0.1, "D_v must be finite, non-negative"),
        ("I_b", (1.0, 1.0), "I_b must be three"),
        ("I_b", (1.0, 1.0, 3.0), "triangle inequality"),
        ("I_b", (1.0, -1.0, 1.0), r"I_b\[1\] must be positive"),
        # Table 3.3's ball (2.44 kg, 0.106 m) can have at most 2/3 m_r r² = 0.018277 kg m²
        ("I_r", 0.019, "exceeds 2/3 m_r r² = 0.0182772 kg m², the thin hollow sphere"),
    ],
)
def test_invalid_values_name_the_field(field, value, message):
    with pytest.raises(ParameterError, match=message):
        BallbotParams(**{field: value})
    assert issubclass(ParameterError, ValueError)


def test_toml_round_trip(tmp_path, params):
    p = dataclasses.replace(params, m_b=40.0, I_b=(10.0, 11.0, 1.0))
    path = tmp_path / "robot.toml"
    path.write_text(p.to_toml())
    assert BallbotParams.from_toml(path) == p


def test_toml_partial_file_takes_thesis_defaults(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text("D_v = 3.68  # CMU planar literature value\n")
    p = BallbotParams.from_toml(path)
    assert p.D_v == 3.68 and p.m_b == 51.66


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("m_b = -3\n", "m_b must be positive"),
        ("mass = 3\n", "unknown parameter.*mass"),
        ("m_b = [1, 2\n", "not valid TOML"),
        ('I_b = "big"\n', "I_b must be three"),
    ],
)
def test_bad_toml_files(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message) as info:
        BallbotParams.from_toml(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="cannot read parameter file"):
        BallbotParams.from_toml(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    ("data", "message"),
    [({1: 2}, "names must be strings, got 1"), ([1], "must be a table of name = value")],
)
def test_a_malformed_mapping_is_a_parameter_error(data, message):
    with pytest.raises(ParameterError, match=message):
        BallbotParams.from_mapping(data)
