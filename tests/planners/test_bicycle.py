"""The rear-axle bicycle's flatness: exact round trips, and an RK4 bicycle driven by the recovered inputs follows
a triple-integrator edge."""

import numpy as np
import pytest

from planners.errors import InvalidInput
from planners.systems.bicycle import (
    bicycle_derivative,
    bicycle_to_flat,
    flat_inputs,
    flat_to_bicycle,
    lateral_acceleration,
)
from planners.systems.triple_integrator import TripleIntegrator


def random_flat(n, seed):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, 400, n), rng.uniform(0, 7.5, n), rng.uniform(15, 36, n),
                            rng.uniform(-3, 3, n), rng.uniform(-6, 4, n), rng.uniform(-4, 4, n)])


def test_round_trips_to_1e_12():
    flat = random_flat(10000, 0)
    car = flat_to_bicycle(flat)
    assert np.allclose(bicycle_to_flat(car), flat, rtol=0, atol=1e-12 * np.abs(flat).max())
    again = flat_to_bicycle(bicycle_to_flat(car))
    assert np.max(np.abs(again - car)) <= 1e-12 * np.abs(car).max()


def test_lateral_acceleration_is_speed_squared_times_curvature():
    flat = random_flat(1000, 1)
    car = flat_to_bicycle(flat, wheelbase=2.7)
    assert np.allclose(lateral_acceleration(flat), car[:, 3] ** 2 * np.tan(car[:, 5]) / 2.7, rtol=1e-12)


def test_rk4_bicycle_driven_by_recovered_inputs_reproduces_an_edge():
    """Lane changes and speed changes of 5 s (triple-integrator quintics in x and y), 1 ms RK4 steps."""
    ti = TripleIntegrator(2)
    a = np.array([[0.0, 1.875, 30.0, 0.0, 0.0, 0.0], [0.0, 5.625, 25.0, 0.0, 1.0, 0.0], [0.0, 1.875, 20.0, 0.2, 0.0, 0.1]])
    b = np.array([[150.0, 5.625, 30.0, 0.0, 0.0, 0.0], [130.0, 1.875, 27.0, 0.0, -0.5, 0.0], [110.0, 5.0, 24.0, 0.0, 0.0, 0.0]])
    # (p, v, a) layout of the model: (x, y, vx, vy, ax, ay)
    T, h = 5.0, 1e-3
    steps = int(round(T / h))
    # the inputs at every half step, in one batch: u[:, 2 i] at t = i h, u[:, 2 i + 1] at t = (i + 1/2) h
    pos, vel, acc, jerk = ti.trajectory(a, b, np.arange(2 * steps + 1) * (0.5 * h), T=T)
    u = flat_inputs(np.concatenate([pos, vel, acc], axis=2).reshape(-1, 6), jerk.reshape(-1, 2)).reshape(3, -1, 2)

    car = flat_to_bicycle(a)
    for step in range(steps):
        k1 = bicycle_derivative(car, u[:, 2 * step])
        k2 = bicycle_derivative(car + 0.5 * h * k1, u[:, 2 * step + 1])
        k3 = bicycle_derivative(car + 0.5 * h * k2, u[:, 2 * step + 1])
        k4 = bicycle_derivative(car + h * k3, u[:, 2 * step + 2])
        car = car + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    want = flat_to_bicycle(b)
    assert np.max(np.abs(car[:, :2] - want[:, :2])) <= 1e-6
    assert np.max(np.abs(car[:, 2:] - want[:, 2:])) <= 1e-6


def test_bad_inputs_name_the_field():
    with pytest.raises(InvalidInput, match="flat"):
        flat_to_bicycle(np.zeros((2, 5)))
    with pytest.raises(InvalidInput, match="speed > 0"):
        flat_to_bicycle(np.zeros((1, 6)))
    with pytest.raises(InvalidInput, match="wheelbase"):
        bicycle_to_flat(np.ones((1, 6)), wheelbase=0.0)
