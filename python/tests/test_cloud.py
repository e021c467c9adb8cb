"""Point clouds from Python: `classify_cloud` takes a numpy array (any float dtype),
a float32 buffer or a list of triples, and answers what `inhand --offline classify
--cloud` answers for the same points; bad clouds are refused in the Rust client's
words, before sending (too many) or by the daemon (a point that is not finite)."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

import inhand

from conftest import binary


def half_cylinder(diameter: float, length: float, n: int, noise: float = 0.5, seed: int = 3) -> np.ndarray:
    """The half of a cylinder facing a camera, tilted, with noise (mm)."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-math.pi / 2, math.pi / 2, n)
    z = rng.uniform(-length / 2, length / 2, n)
    r = diameter / 2
    points = np.stack([r * np.cos(theta), r * np.sin(theta), z], axis=1)
    tilt = np.array([[1, 0, 0], [0, math.cos(0.7), -math.sin(0.7)], [0, math.sin(0.7), math.cos(0.7)]])
    return points @ tilt.T + rng.normal(0.0, noise, points.shape)


def offline(points: np.ndarray, tmp_path) -> dict:
    path = tmp_path / "cloud.xyz"
    np.savetxt(path, points.astype(np.float32), fmt="%.9g")
    out = subprocess.run(
        [str(binary("inhand")), "--offline", "--json", "classify", "--cloud", str(path)],
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout)


@pytest.mark.parametrize("diameter, length, slug", [(15.0, 130.0, "pen"), (66.0, 115.0, "mug-body")])
def test_a_cloud_is_fitted_and_classed_as_offline(daemon, tmp_path, diameter, length, slug):
    client = inhand.Client(daemon.prefix)
    points = half_cylinder(diameter, length, 20_000)
    fit = client.classify_cloud(points)
    doc = offline(points, tmp_path)
    assert isinstance(fit, inhand.CloudFit)
    assert fit.method == doc["fit"]["method"] == "cylinder"
    assert fit.diameter_mm == pytest.approx(doc["fit"]["diameter_mm"], abs=1e-9)
    assert fit.length_mm == pytest.approx(doc["fit"]["length_mm"], abs=1e-9)
    assert abs(fit.diameter_mm - diameter) < 1.0
    names = list(doc["posterior"])
    assert names[fit.classification.class_index] == doc["class"] == slug
    # A cylinder plans as its class's first object, the one named as the class.
    assert client.model().value.objects[fit.classification.object].replace(" ", "-") == slug
    # float64, float32 and a list of triples give the same answer.
    assert client.classify_cloud(points.astype(np.float32)) == fit
    assert client.classify_cloud(points.astype(np.float32).tolist()) == fit


def test_bad_clouds_are_refused_in_the_rust_words(daemon):
    client = inhand.Client(daemon.prefix)
    too_many = np.zeros((65_537, 3), dtype=np.float32)
    with pytest.raises(inhand.Rejected) as refused:
        client.classify_cloud(too_many)
    assert refused.value.field == "point_count"
    assert "65537 points: at most 65536 per cloud (subsample it first)" in str(refused.value)
    points = half_cylinder(15.0, 130.0, 500)
    points[321] = [math.nan, 0.0, 1.5]
    with pytest.raises(inhand.Rejected) as refused:
        client.classify_cloud(points)
    assert refused.value.field == "points" and refused.value.index == 321
    assert "point 321 is not finite: (NaN, 0, 1.5)" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.classify_cloud([(1.0, 2.0, 3.0)] * 5)
    assert "5 points: at least 20 are needed to fit a cylinder" in str(refused.value)
    with pytest.raises(inhand.Rejected) as refused:
        client.classify_cloud(half_cylinder(15.0, 130.0, 200) / 1000.0)
    assert "--units m" in str(refused.value)
    with pytest.raises(TypeError):
        client.classify_cloud(np.zeros((10, 2)))
