"""Tuning the controller from outside, as a user would in an external tool:
a small search over the PID gains of the `pid` mode, rerunning the pressing
phase of a ramp (0 -> 120 mm at 50 mm/s) from the same saved FMU state for
each candidate. The error measure is the force-tracking MAE of pedal_force
against reference_force over the pressing phase."""

import itertools

from conftest import ramp

PRESS_START = 0.2
PRESS_END = 0.2 + 0.120 / 0.050 + 0.040


def mae(pedal, driver):
    errors = []
    while pedal.time < PRESS_END - 1e-9:
        pedal.set('pedal_displacement', driver(pedal.time))
        force, reference = pedal.get('pedal_force', 'reference_force')
        errors.append(abs(force - reference))
        pedal.step()
    return sum(errors) / len(errors)


def test_a_pid_gain_search_with_save_restore_lowers_the_tracking_error(new_pedal):
    pedal = new_pedal(start_values={'controller_mode': 3})   # pid
    driver = ramp(50)
    while pedal.time < PRESS_START - 1e-9:
        pedal.set('pedal_displacement', driver(pedal.time))
        pedal.step()
    start = pedal.slave.getFMUstate()

    def evaluate(kp, ki):
        pedal.slave.setFMUstate(start)
        pedal.time = PRESS_START
        pedal.set('pid_kp', kp)
        pedal.set('pid_ki', ki)
        return mae(pedal, driver)

    default = evaluate(1.0, 10.0)
    assert evaluate(1.0, 10.0) == default, 'restored runs must coincide'
    results = {(kp, ki): evaluate(kp, ki)
               for kp, ki in itertools.product([1.0, 2.0, 4.0, 8.0], [10.0, 30.0, 100.0])}
    (kp, ki), best = min(results.items(), key=lambda item: item[1])
    print(f'pid MAE: default (kp=1, ki=10) {default:.2f} N, best (kp={kp}, ki={ki}) {best:.2f} N')
    assert best < 0.9 * default
    assert (kp, ki) != (1.0, 10.0)
