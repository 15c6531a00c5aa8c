import math

import numpy as np
import pytest

from radar.backscatter import (
    ConstantGamma,
    ConstantSigma0,
    Hagfors,
    Muhleman,
    mars_estimate,
    model_names,
    sigma0_model,
)
from radar.errors import ConfigError


def test_mars_estimate_follows_the_papers_text():
    m = mars_estimate()
    db = m.sigma0_db(np.radians([0.0, 3.0, 39.0, 60.0, 75.0]))
    np.testing.assert_allclose(db, [-5.0, -5.0, -12.5, -16.875, -20.0], atol=1e-9)
    assert m.includes_quasi_specular
    theta = np.radians(np.linspace(0, 90, 91))
    assert np.all(np.diff(m.sigma0_db(theta)) <= 1e-12)  # monotone


def test_closed_forms():
    t = np.radians([0.0, 30.0, 60.0])
    np.testing.assert_allclose(ConstantGamma(-10.0).sigma0(t), 0.1 * np.cos(t))
    mu = Muhleman()
    # the published law (Muhleman 1964, as used for Magellan): 0.0118 cos t / (sin t + 0.111 cos t)^3
    assert mu.sigma0(0.0) == pytest.approx(0.0118 / 0.111**3, rel=1e-12, abs=0)
    assert mu.sigma0_db(0.0) == pytest.approx(9.36, abs=0.01)
    assert mu.sigma0(math.radians(45)) == pytest.approx(0.0118 * math.cos(math.pi / 4) / (math.sin(math.pi / 4)
                                                        + 0.111 * math.cos(math.pi / 4)) ** 3, rel=1e-12, abs=0)
    # the 0.0188 of an earlier default is 2.0 dB above it at every angle; a material can still ask for it
    assert Muhleman(k=0.0188).sigma0_db(t) - mu.sigma0_db(t) == pytest.approx(np.full(3, 2.02), abs=0.01)
    h = Hagfors(0.07, 100.0)
    assert h.sigma0(0.0) == pytest.approx(0.07 * 100 / 2)  # rho0 C / 2 at nadir: 5.4 dB
    # the drop at twice the rms slope follows the (cos^4 + C sin^2)^(-3/2) law
    assert h.sigma0_db(0.0) - h.sigma0_db(2 * math.atan(0.1)) == pytest.approx(10 * 1.5 * math.log10(
        math.cos(2 * math.atan(0.1)) ** 4 + 100 * math.sin(2 * math.atan(0.1)) ** 2), rel=1e-9, abs=0)
    assert mu.includes_quasi_specular and h.includes_quasi_specular
    assert not ConstantGamma(-10).includes_quasi_specular


def test_registry_by_name():
    assert set(model_names()) >= {"constant", "constant_gamma", "muhleman", "hagfors", "table", "mars_estimate"}
    c = sigma0_model("constant", sigma0_db=-20.0)
    np.testing.assert_allclose(c.sigma0(np.zeros(3)), 0.01)
    assert not c.includes_quasi_specular
    tab = sigma0_model("table", theta_deg=[0, 30, 60], sigma0_db=[-5, -11, -17])
    assert tab.sigma0_db(math.radians(45)) == pytest.approx(-14.0)
    assert tab.sigma0_db(math.radians(80)) == pytest.approx(-17.0)  # held outside
    with pytest.raises(ConfigError, match="unknown 'lambert'"):
        sigma0_model("lambert")
    with pytest.raises(ConfigError, match=r"^sigma0\b"):
        sigma0_model("muhleman", sigma0=1.0)
    with pytest.raises(ConfigError, match=r"^theta"):
        sigma0_model("table", theta_deg=[10, 5], sigma0_db=[0, 0])


@pytest.mark.parametrize("model", [
    sigma0_model("constant", sigma0_db=-20.0), ConstantGamma(-10.0), Muhleman(), Muhleman(k=0.05, c=0.3),
    Hagfors(0.07, 100.0), Hagfors(0.2, 8.0), sigma0_model("table", theta_deg=[0, 30, 60], sigma0_db=[-5, -11, -17]),
    mars_estimate(),
], ids=lambda m: type(m).__name__)
def test_sigma0_of_the_cosine_is_sigma0_of_the_angle(model):
    # the propagation hands the models cos(theta); each closed form in the cosine (sin = sqrt(1 - cos^2) on
    # [0, pi/2]) is the model's own law to rounding, from nadir to grazing
    theta = np.linspace(0.0, math.pi / 2, 2001)
    np.testing.assert_allclose(model.sigma0_cos(np.cos(theta)), model.sigma0(theta), rtol=1e-11, atol=1e-300)
    # beyond the clip: a cosine a hair outside [-1, 1] from rounding is the end point, not a NaN
    assert np.isfinite(model.sigma0_cos(np.array([1.0 + 1e-15])))[0]


@pytest.mark.parametrize("make, name", [
    (lambda: ConstantSigma0(float("nan")), "sigma0_db"),  # the parameter as a file names it
    (lambda: ConstantSigma0(True), "sigma0_db"),
    (lambda: ConstantGamma(float("inf")), "gamma_db"),
    (lambda: Muhleman(k=0.0), "k"),
    (lambda: Muhleman(k=-1.0, c=-1.0), "k"),  # checked in field order
    (lambda: Muhleman(c=-0.1), "c"),
    (lambda: Hagfors(reflectivity=-0.07), "reflectivity"),
    (lambda: Hagfors(c_param=0), "c_param"),
])
def test_bad_parameters_name_the_parameter(make, name):
    with pytest.raises(ConfigError, match=f"^{name}: must be a finite"):
        make()


def test_constant_levels_may_be_any_finite_number():
    assert ConstantSigma0(0.0).sigma0(0.3) == 1.0
    assert ConstantGamma(20.0).sigma0(0.0) == pytest.approx(100.0)
