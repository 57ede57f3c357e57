"""The randomized truth benchmark (tests/python/truth): draws cases, makes
their records, runs `mrpedal calibrate` on each and prints the confusion
table by family.

    .venv/bin/python benches/truth_benchmark.py --tier full --cases 300 --out target/truth-full.json

The CI tier (`--tier ci`: 5-14 s records, at most 1 kHz) is what
tests/python/test_truth_benchmark.py runs with its thresholds; the full tier
(5-120 s, 200 Hz-2 kHz) is the table in docs/measurement.md. Seeds are 0..cases-1 after
`--first`, so a run is repeatable.
"""

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'python'))

from truth import score  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--tier', choices=('ci', 'full'), default='full')
    parser.add_argument('--cases', type=int, default=300)
    parser.add_argument('--first', type=int, default=0, help='first seed')
    parser.add_argument('--family', help='only this family')
    parser.add_argument('--jobs', type=int, default=2, help='cases made and scored at once')
    parser.add_argument('--out', help='write every case\'s row here (JSON)')
    parser.add_argument('--keep', help='keep the records in this folder')
    parser.add_argument('--verbose', action='store_true', help='one line per case as it ends')
    args = parser.parse_args()
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
    seeds = range(args.first, args.first + args.cases)
    started = time.monotonic()
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(score.evaluate, s, args.tier, args.family, args.keep) for s in seeds]
        for f in futures:
            row = f.result()
            rows.append(row)
            if args.verbose:
                print(_line(row), flush=True)
    print(f'\n{len(rows)} cases, tier {args.tier}, seeds {args.first}..{args.first + args.cases - 1}, '
          f'{time.monotonic() - started:.0f} s\n')
    print(score.table(rows))
    failures = [r for r in rows if _failed(r)]
    if failures:
        print('\nWhat failed:')
        for r in failures:
            print(_line(r))
    if args.out:
        with open(args.out, 'w') as f:
            json.dump(rows, f, indent=1, default=lambda o: o.item() if hasattr(o, 'item') else str(o))


def _failed(r):
    return (r.get('false_claim') or r.get('missed') or r.get('at_noise_too_high')
            or not r.get('verdict_ok') or not r.get('signature_ok', True)
            or (r.get('floor') is not None and not r.get('floor_ok'))
            or r.get('values_ok', 0) < r.get('values_checked', 0))


def _line(r):
    extras = []
    if r.get('false_claims'):
        extras.append(f"false {r['false_claims']}")
    if r.get('missed'):
        extras.append(f"missed {r['missed']}")
    if r.get('values_checked', 0) > r.get('values_ok', 0):
        extras.append(f"values {r['values']}")
    if not r.get('verdict_ok'):
        extras.append('verdict')
    if r.get('at_noise_too_high'):
        extras.append('at-noise too high')
    if r.get('signature_expected') and not r.get('signature_ok'):
        extras.append(f"signature {r.get('signature')} for {r['signature_expected']}")
    if r.get('floor') is not None and not r.get('floor_ok'):
        extras.append(f"floor {r['floor']:.2f} for {r['noise']}")
    ratio = r.get('ratio')
    return (f"{r['case']:34} {r['source']:6} {r['mode']:17} {r['replay']:11} {r['rate']:6.0f} Hz "
            f"{r['duration']:5.1f} s σ {r['noise']:.2f}: {r.get('verdict')} "
            f"{'' if ratio is None else f'{ratio:.2f} '}claims {r.get('claims')} "
            f"[{r.get('elapsed', 0):.1f} s] {'; '.join(extras)}")


if __name__ == '__main__':
    main()
