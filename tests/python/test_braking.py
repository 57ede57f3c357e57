"""Co-simulation of the pedal simulator FMU with a braking vehicle written
in Python (vehicle.py): a master loop at 1 ms sets the driver's pedal
displacement, reads brake_demand, steps the FMU and the vehicle.

Rust reference numbers (flywheel bench of Table 1, 1 ms):
- native `mrpedal::sim`, nominal driver (`cargo run --release --example
  braking_reference`): emergency 5.517 s, normal 6.772 s;
- `cargo run --release -- paper --json` (main at 9e7ce3f; its runs use a
  slightly varied driver): emergency 5.518 s, normal 6.812 s.
The driver is the Rust tool's: emergency presses to 120 mm at 300 mm/s,
normal to 104 mm at 100 mm/s, after 0.2 s, and holds. The Python bench has
no bearing drag (Rust: 0.5 N m) and its own integration. Tolerance 2 %;
measured differences +0.2 % to +0.6 % (print them with `pytest -s`).
"""

import pytest

from conftest import Driver
from vehicle import MAX_TORQUE, FlywheelBench, QuarterCar

RUST_BENCH = {'emergency': 5.517, 'normal': 6.772}
PAPER_JSON = {'emergency': 5.518, 'normal': 6.812}
TOLERANCE = 0.02
V0 = 24.0


def emergency(speed_factor=1.0):
    return Driver().hold(0.2).move_to(0.120, 0.300 * speed_factor)


def normal(speed_factor=1.0):
    return Driver().hold(0.2).move_to(0.104, 0.100 * speed_factor)


def brake(pedal, driver, vehicle, limit=15.0, h=0.001):
    """Returns the braking time: first brake demand > 0 to standstill."""
    start = None
    while pedal.time < limit:
        pedal.set('pedal_displacement', driver(pedal.time))
        demand = pedal.get('brake_demand')
        if start is None and demand > 0.0:
            start = pedal.time
        if start is not None and pedal.time > start and vehicle.stopped():
            return pedal.time - start
        pedal.step(h)
        vehicle.advance(demand, h)
    raise AssertionError('the vehicle did not stop')


@pytest.mark.parametrize('name,driver', [('emergency', emergency), ('normal', normal)])
def test_bench_braking_times_agree_with_the_rust_tool(new_pedal, name, driver):
    t = brake(new_pedal(), driver(), FlywheelBench(V0))
    print(f'{name}: Python bench {t:.3f} s, Rust {RUST_BENCH[name]:.3f} s, '
          f'difference {100 * (t / RUST_BENCH[name] - 1):+.2f} %')
    assert t == pytest.approx(RUST_BENCH[name], rel=TOLERANCE)
    assert t == pytest.approx(PAPER_JSON[name], rel=TOLERANCE)


def test_emergency_is_faster_than_normal_and_repeatable(new_pedal):
    te = brake(new_pedal(), emergency(), FlywheelBench(V0))
    tn = brake(new_pedal(), normal(), FlywheelBench(V0))
    assert te < tn - 0.5
    # Two runs coincide; a driver 3 % faster or slower changes little.
    assert brake(new_pedal(), emergency(), FlywheelBench(V0)) == te
    for factor in (0.97, 1.03):
        assert abs(brake(new_pedal(), emergency(factor), FlywheelBench(V0)) - te) < 0.02


@pytest.mark.parametrize('name,driver', [('emergency', emergency), ('normal', normal)])
def test_quarter_car_stops_without_locking(new_pedal, name, driver):
    car = QuarterCar(V0)
    t = brake(new_pedal(), driver(), car)
    # Full brake torque decelerates the corner's mass plus the wheel's
    # inertia; normal braking uses 84 % of it (104 mm).
    demand = 1.0 if name == 'emergency' else (0.104 - 0.020) / 0.100
    r = car.radius
    decel = demand * MAX_TORQUE / r / (car.corner_mass + car.wheel_inertia / r ** 2)
    estimate = V0 / decel
    print(f'{name}: quarter-car {t:.3f} s, estimate {estimate:.3f} s, max slip {car.max_slip:.3f}')
    assert car.max_slip < 0.1, 'the wheel locked'
    assert t == pytest.approx(estimate, rel=0.08)
    assert t > brake(new_pedal(), driver(), FlywheelBench(V0))
