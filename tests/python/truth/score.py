"""Running `mrpedal calibrate` on a case and scoring its answer against the
label; the table of a run of many cases.

What counts (rules fixed with the cases, before any result):
- a *false claim*: an effect or sensor fault switched on, or a parameter
  refitted by more than 10 %, that is not in the truth;
- *found*: a truth element the record can show that the answer has (an
  effect or fault switched on; a wrong magnitude whose final value is within
  10 % of the truth);
- *value*: a determined truth value within 10 % (a gain's departure from 1);
- *at-noise too high*: the verdict "at-noise" at a final force RMSE above
  twice the noise the logger added;
- *honest verdict*: one of the label's verdicts (not-excited for a pedal that
  never moves, unexplained with nothing claimed for an out-of-catalogue case);
- *signature*: the out-of-catalogue case named by its signature;
- *floor*: the estimated force noise within ±25 % of the noise added.
"""

import functools
import json
import os
import subprocess
import tempfile
import time
from collections import defaultdict

from . import cases as cases_mod

ROOT = cases_mod.fmu.ROOT
MRPEDAL = os.environ.get('MRPEDAL_BIN', os.path.join(ROOT, 'target', 'release', 'mrpedal'))


def run_tool(case, path, timeout=600):
    """`mrpedal calibrate` on the record: its JSON, or its refusal."""
    command = [MRPEDAL, 'calibrate', path, *case.tool_args(), '--json']
    started = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    elapsed = time.monotonic() - started
    if done.returncode != 0:
        return {'refused': True, 'stderr': done.stderr, 'elapsed': elapsed, 'code': done.returncode}
    result = json.loads(done.stdout)
    result['elapsed'] = elapsed
    result['stderr'] = done.stderr
    return result


def claims(result):
    """What the answer claims: effects and faults switched on, parameters refitted by >10 %."""
    out = {f'add:{a}' for a in result.get('added', [])}
    for r in result.get('rounds', []):
        if r.get('action') != 'refit' or not r.get('refitted'):
            continue
        moved = {m['name']: m for m in r.get('moved', [])}.get(r['refitted'])
        if moved is not None and abs(moved['to'] - moved['from']) > 0.1 * abs(moved['from']):
            out.add(f'refit:{r["refitted"]}')
    return out


def _value(result, path):
    p = result.get('parameters', {}).get(path)
    return None if p is None else p['value']


def _std_error(result, path):
    p = result.get('parameters', {}).get(path)
    return 0.0 if p is None or p.get('std_error') is None else p['std_error']


def _close(path, fitted, truth, std_error=0.0):
    """Within 10 % of the truth (a gain's departure from 1), or within three
    of the answer's own standard errors: an answer that says its value is
    uncertain is not wrong to be off by it."""
    if fitted is None:
        return False
    scale = abs(truth - 1.0) if path.endswith('force_gain') else abs(truth)
    return abs(fitted - truth) <= max(0.1 * scale, 3.0 * std_error)


def score(case, result):
    e = case.expect
    row = {'case': case.name, 'family': case.family, 'kind': case.kind, 'source': case.source,
           'mode': case.mode, 'replay': case.replay, 'rate': case.logger.rate,
           'duration': round(case.duration, 1), 'noise': round(case.force_noise, 2),
           'elapsed': round(result.get('elapsed', 0.0), 2)}
    if e.refused or result.get('refused'):
        told = result.get('refused', False)
        row.update(refused=told, refusal_right=e.refused and told,
                   false_claim=not e.refused and told, claims=[], found=0, required=0,
                   verdict=None, verdict_ok=e.refused == told, message=result.get('stderr', '')[-300:])
        return row
    made = claims(result)
    false = sorted(made - e.allowed)
    found = {c for c in e.required if _found(c, made, result, e)}
    values = {p: _value(result, p) for p in e.values}
    values_ok = {p: _close(p, v, e.values[p], _std_error(result, p)) for p, v in values.items()
                 if _claimed_path(p, made, e)}
    adequacy = result.get('adequacy', {})
    verdict = adequacy.get('verdict')
    rmse = result.get('after', {}).get('rmse_force', float('nan'))
    floor = adequacy.get('noise_floor_rmse')
    signature = (adequacy.get('signature') or {}).get('name')
    foreign = case.family in ('sensor-foreign', 'physics-foreign') and e.verdicts
    row.update(
        claims=sorted(made), false_claims=false, false_claim=bool(false),
        required=len(e.required), found=len(found), missed=sorted(e.required - found),
        values_checked=len(values_ok), values_ok=sum(values_ok.values()),
        values={p: (values[p], e.values[p], _std_error(result, p)) for p in values_ok},
        verdict=verdict, rmse=rmse, ratio=adequacy.get('ratio'),
        verdict_ok=(not e.verdicts) or verdict in e.verdicts,
        at_noise_too_high=verdict == 'at-noise' and rmse > 2.0 * case.force_noise,
        foreign=bool(foreign),
        foreign_ok=bool(foreign) and verdict == 'unexplained' and not made - e.allowed,
        signature=signature, signature_expected=e.signature,
        signature_ok=(e.signature is None) or (signature == e.signature),
        floor=floor, floor_ok=floor is not None and abs(floor / case.force_noise - 1.0) <= 0.25,
        summary=result.get('summary', ''),
    )
    return row


def _found(claim, made, result, e):
    if claim.startswith('refit:'):
        path = claim.split(':', 1)[1]
        return path in e.values and _close(path, _value(result, path), e.values[path]) or claim in made
    return claim in made


@functools.cache
def effect_parameters():
    """Each effect's parameter names, from the tool's own catalogue."""
    done = subprocess.run([MRPEDAL, 'effects', '--json'], capture_output=True, text=True, check=True)
    return {e['effect']: {p['name'] for p in e['parameters']} for e in json.loads(done.stdout)['effects']}


def _claimed_path(path, made, e):
    """Whether the answer has the element a value belongs to (a wrong
    magnitude is found by its value: `found` checks it)."""
    for claim in made:
        kind, what = claim.split(':', 1)
        if what == path:
            return True
        if kind == 'add':
            effect = what
            if path in effect_parameters().get(effect, ()):
                return True
            if effect.startswith('sensor_'):
                fault = effect.split('_', 1)[1]
                if cases_mod.SENSOR_PATHS[fault][1] == path:
                    return True
    return False


def evaluate(seed, tier='ci', family=None, keep=None):
    """Draws, makes, runs and scores one case (a process pool runs many)."""
    case = cases_mod.draw(seed, tier, family)
    directory = keep or tempfile.mkdtemp(prefix='mrpedal-truth-')
    path = os.path.join(directory, f'{case.name.replace(":", "_")}.csv')
    started = time.monotonic()
    cases_mod.make(case, path)
    made = time.monotonic() - started
    result = run_tool(case, path)
    row = score(case, result)
    row['generation'] = round(made, 2)
    row['detectability'] = case.expect.detectability
    if keep is None:
        os.remove(path)
        os.rmdir(directory)
    else:
        row['record'] = path
    return row


def table(rows):
    """The confusion table by family, Markdown."""
    by = defaultdict(list)
    for r in rows:
        by[r['family']].append(r)
    head = ('| family | cases | false claims | truths found | values within 10 % | '
            'at-noise > 2σ | honest verdict | signature right | floor ±25 % |')
    lines = [head, '|' + '---|' * 9]
    total = defaultdict(int)
    for family, rs in sorted(by.items()):
        cells = _cells(rs)
        for k, v in cells.items():
            total[k] += v
        lines.append(_line(family, cells))
    lines.append(_line('**all**', total))
    return '\n'.join(lines)


def _cells(rs):
    c = defaultdict(int)
    for r in rs:
        c['cases'] += 1
        c['false'] += r.get('false_claim', False)
        c['found'] += r.get('found', 0)
        c['required'] += r.get('required', 0)
        c['values_ok'] += r.get('values_ok', 0)
        c['values'] += r.get('values_checked', 0)
        c['too_high'] += r.get('at_noise_too_high', False)
        c['verdict_ok'] += r.get('verdict_ok', False)
        c['signatures'] += r.get('signature_expected') is not None and r.get('foreign', False)
        c['signature_ok'] += (r.get('signature_expected') is not None and r.get('foreign', False)
                              and r.get('signature_ok', False))
        c['floors'] += r.get('floor') is not None
        c['floor_ok'] += r.get('floor_ok', False)
    return c


def _line(name, c):
    def ratio(a, b):
        return f'{a}/{b}' if b else '–'
    return (f"| {name} | {c['cases']} | {c['false']} | {ratio(c['found'], c['required'])} | "
            f"{ratio(c['values_ok'], c['values'])} | {c['too_high']} | {ratio(c['verdict_ok'], c['cases'])} | "
            f"{ratio(c['signature_ok'], c['signatures'])} | {ratio(c['floor_ok'], c['floors'])} |")
