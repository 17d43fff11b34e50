"""Slider-base interface map: consistent for fields, conservative for loads."""

import numpy as np
import pytest

from components.interface import InterfaceMap

BASE_X = np.concatenate([np.linspace(-20e-3, -10e-3, 6)[:-1], np.linspace(-10e-3, 10e-3, 81),
                         np.linspace(10e-3, 20e-3, 6)[1:]])
SLIDER_X = np.linspace(-5e-3, 5e-3, 33)  # not aligned with the base nodes


@pytest.mark.parametrize("offset", [0.0, 1.234e-3, -5e-3])
def test_consistent_and_conservative(offset):
    m = InterfaceMap(BASE_X, SLIDER_X, offset)
    np.testing.assert_allclose(np.asarray(m.P.sum(axis=1)).ravel(), 1.0, rtol=1e-15)
    linear = 3.0 + 200.0 * BASE_X
    np.testing.assert_allclose(m.to_slider(linear), 3.0 + 200.0 * (SLIDER_X + offset), rtol=1e-13)
    np.testing.assert_allclose(m.to_slider(np.sin(BASE_X * 300)), m.P @ np.sin(BASE_X * 300), rtol=1e-14)
    loads = np.random.default_rng(0).random(SLIDER_X.size)
    assert m.to_base(loads).sum() == pytest.approx(loads.sum(), rel=1e-14)
    np.testing.assert_allclose(m.to_base(loads), m.P.T @ loads, rtol=1e-14, atol=1e-16)
    # transpose pair: <P f, F> = <f, P^T F>
    f = np.cos(BASE_X * 500)
    assert np.dot(m.to_slider(f), loads) == pytest.approx(np.dot(f, m.to_base(loads)), rel=1e-13)


def test_slider_beyond_the_base_is_refused():
    with pytest.raises(ValueError, match=r"offset X = 0.016 m .* outside the base surface"):
        InterfaceMap(BASE_X, SLIDER_X, 16e-3)
    with pytest.raises(ValueError, match="sorted"):
        InterfaceMap(BASE_X[::-1], SLIDER_X, 0.0)
