"""The randomized truth benchmark's CI tier (tests/python/truth): 48 cases
drawn from fixed seeds (records of 5-14 s at 200 Hz-1 kHz, truths from the
FMU and from the second implementation), run through `mrpedal calibrate`,
scored against their labels. Its thresholds are this test's assertions; the
full tier (benches/truth_benchmark.py, 300 cases) is the table of
docs/measurement.md, "The truth benchmark".
"""

import os
from concurrent.futures import ProcessPoolExecutor

import pytest

from truth import score

SEEDS = range(48)

# Full-tier cases kept because they surprised (issue 19): a record of the
# second implementation of the physics whose small structural difference a
# force gain, a hysteresis weight and a spring each fit alike, and one of
# them was claimed.
ALIKE = (5245, 5281)


@pytest.fixture(scope='module')
def rows():
    if not os.path.isfile(score.MRPEDAL):
        pytest.fail(f'{score.MRPEDAL} is missing: build it with `cargo build --release`', pytrace=False)
    with ProcessPoolExecutor(max_workers=2) as pool:
        out = list(pool.map(score.evaluate, SEEDS, ['ci'] * len(SEEDS)))
    print('\n' + score.table(out))
    return out


def share(rows, hit, of):
    chosen = [r for r in rows if of(r)]
    return sum(1 for r in chosen if hit(r)), len(chosen)


def test_changes_that_fit_alike_are_not_claimed():
    if not os.path.isfile(score.MRPEDAL):
        pytest.fail(f'{score.MRPEDAL} is missing: build it with `cargo build --release`', pytrace=False)
    rows = [score.evaluate(seed, 'full') for seed in ALIKE]
    false = [(r['case'], r['false_claims']) for r in rows if r.get('false_claim')]
    assert not false, false


def test_no_verdict_at_the_noise_above_twice_the_noise(rows):
    too_high = [r['case'] for r in rows if r.get('at_noise_too_high')]
    assert not too_high, too_high


def test_few_claims_that_are_not_in_the_truth(rows):
    false = [(r['case'], r['false_claims']) for r in rows if r.get('false_claim')]
    assert len(false) <= 3, false


def test_truths_the_record_shows_are_found_at_their_values(rows):
    found = sum(r.get('found', 0) for r in rows)
    required = sum(r.get('required', 0) for r in rows)
    assert required >= 20 and found >= 0.8 * required, (found, required)
    ok = sum(r.get('values_ok', 0) for r in rows)
    checked = sum(r.get('values_checked', 0) for r in rows)
    assert checked >= 15 and ok >= 0.8 * checked, (ok, checked)


def test_a_pedal_that_never_moves_and_a_time_column_in_ms_get_their_own_answer(rows):
    still = [r for r in rows if r['family'] == 'not-excited']
    assert still and all(r['verdict'] == 'not-excited' for r in still), still
    ms = [r for r in rows if r['kind'] == 'ms']
    assert ms and all(r.get('refusal_right') for r in ms), [r.get('message') for r in ms]


def test_out_of_the_catalogue_is_unexplained_and_named(rows):
    ok, n = share(rows, lambda r: r.get('foreign_ok'), lambda r: r.get('foreign'))
    assert n >= 4 and ok >= 0.75 * n, (ok, n)
    named, n = share(rows, lambda r: r.get('signature_ok'),
                     lambda r: r.get('foreign') and r.get('signature_expected'))
    assert n >= 3 and named >= 0.7 * n, (named, n)


def test_the_noise_floor_measures_the_sensor(rows):
    ok, n = share(rows, lambda r: r.get('floor_ok'), lambda r: r.get('floor') is not None)
    assert ok >= 0.95 * n, (ok, n)
