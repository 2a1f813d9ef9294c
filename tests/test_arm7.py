"""The shipped seven-joint MJCF arm (models/arm7.xml) and its Moon version: equivalent to rounding, with negative controls.

models/arm7_moon.xml is written by `equiv-bench scale models/arm7.xml --gravity 1.62 m/s^2
--length 2 --mass 8 --name arm7_moon`: it must stay that transform (compared number by number,
as the generated models are)."""

from __future__ import annotations

import pytest
from conftest import EXPERIMENTS, MODELS
from test_models_committed import xml_differences

import equiv_bench as eb
from equiv_bench.api import scale_mjcf


@pytest.mark.parametrize("name", ["arm7_pd.yaml", "arm7_prototype_pd.yaml"])
def test_the_shipped_arm7_experiments_are_equivalent_to_rounding(name: str) -> None:
    result = eb.run(EXPERIMENTS / name)
    assert result.equivalent and max(result.relative_errors[c] for c in ("q", "qd", "torque")) < 1e-12, result.verdict.text


@pytest.mark.parametrize(("field", "words"), [("body.link4.mass", "body 'link4' mass"), ("joint.joint2.damping", "joint 'joint2' damping")])
def test_a_prototype_off_in_one_field_is_not_equivalent_and_named(field: str, words: str) -> None:
    """The negative control: the Moon arm with one field 5% off."""
    exp = eb.load_experiment(EXPERIMENTS / "arm7_pd.yaml")
    exp = exp.model_copy(update={"system2": exp.system2.model_copy(update={"errors": {field: 0.05}})})
    result = eb.run(exp)
    assert not result.equivalent and any(words in c for c in result.verdict.causes), result.verdict.text


def test_the_committed_moon_arm_is_the_transform_of_the_earth_arm(tmp_path) -> None:
    out = tmp_path / "arm7_moon.xml"
    scale_mjcf(MODELS / "arm7.xml", out, gravity="1.62 m/s^2", length=2, mass=8, name="arm7_moon")
    differences = xml_differences((MODELS / "arm7_moon.xml").read_text(), out.read_text())
    assert not differences, "models/arm7_moon.xml is stale (rerun equiv-bench scale): " + "; ".join(differences[:5])
