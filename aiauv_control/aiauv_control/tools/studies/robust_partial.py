"""``scripts/study_law_b.sh --robustness-report DIR``: robustness as distributions, from a sweep
directory (``scripts/sweep.sh``) whether it finished or not.

Reads ``DIR/results.jsonl`` (one row per finished sample, :mod:`aiauv_control.tools.sweep.
engine`) and writes ``DIR/partial.md``: per law and per case, the sample count, the failure
rate (status not ``ok``: diverged or failed), and the 50th/95th/99th percentiles over the
samples that ran to the end of the base error's max and RMS norm [mm], the worst attitude
RMS [deg], the thrust RMS [N] and the saturated fraction (share of control ticks with any
thruster at the limit); the lost count (samples that ran to the end but above
:data:`LOST_POS_M` RMS in position or :data:`LOST_ATT_DEG` RMS in any attitude angle, with the
angle or the position that lost them); the throughput (samples per minute of wall time, from the
rows' finish order and their wall times). A sweep still running is reported as partial.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from aiauv_control.tools.common import fail

PCTS = (50, 95, 99)
#: "Lost": a sample that ran to the end but tracks worse than this [m] / [deg] RMS: 10 cm or
#: 5 deg is 30x law A's nominal error and beyond what a tank's working volume forgives.
LOST_POS_M = 0.10
LOST_ATT_DEG = 5.0
#: (label, unit, function of a row's metrics -> value or None)
MEASURES = (
    ('base error max', 'mm', lambda m: 1e3 * m['base_error_max_m']),
    ('base error RMS', 'mm', lambda m: 1e3 * m['base_error_rms_m']),
    ('worst attitude RMS', 'deg', lambda m: max(v['rms'] for v in
                                               m['attitude_error_deg'].values())),
    ('thrust RMS', 'N', lambda m: m['thrust']['rms_N']),
    ('saturated ticks', '-', lambda m: m['thrust']['saturated_tick_fraction']),
    ('thrust total variation', 'N/s', lambda m: m['thrust'].get('total_variation_N_per_s')),
)


def _vals(rows: Sequence[Dict[str, Any]], f) -> List[float]:
    out = []
    for r in rows:
        try:
            v = f(r['metrics'])
        except (KeyError, TypeError, ValueError):
            continue
        if v is not None and np.isfinite(v):
            out.append(float(v))
    return out


def lost_by(metrics: Dict[str, Any]) -> List[str]:
    """What loses a finished sample: 'position' and/or the attitude angles above the limits
    (empty: not lost)."""
    out = ['position'] if metrics['base_error_rms_m'] > LOST_POS_M else []
    return out + [k for k, v in metrics['attitude_error_deg'].items()
                  if v['rms'] > LOST_ATT_DEG]


def summary(rows: Sequence[Dict[str, Any]]) -> Dict[str, Any]:
    """Count, failure rate, lost count and percentiles of :data:`MEASURES` over ``rows``."""
    ok = [r for r in rows if r.get('status') == 'ok']
    lost = [lost_by(r['metrics']) for r in ok]
    why: Dict[str, int] = {}
    for w in lost:
        for k in w:
            why[k] = why.get(k, 0) + 1
    out: Dict[str, Any] = {'n': len(rows), 'failed': len(rows) - len(ok),
                           'failure_rate': (len(rows) - len(ok)) / len(rows) if rows else None,
                           'lost': sum(1 for w in lost if w), 'lost_by': why}
    for label, _unit, f in MEASURES:
        v = _vals(ok, f)
        out[label] = None if not v else [float(x) for x in np.percentile(v, PCTS)]
    return out


def table(groups: Dict[str, Dict[str, Any]]) -> str:
    head = ('| group | samples | failed | ' + ' | '.join(
        f'{label} [{unit}] p{"/p".join(str(p) for p in PCTS)}' for label, unit, _ in MEASURES)
        + ' |')
    head = head.replace('| failed |', '| failed | lost |')
    lines = [head, '|' + '---|' * (4 + len(MEASURES))]
    for name, s in groups.items():
        cells = ['—' if s[label] is None else ' / '.join(f'{x:.3g}' for x in s[label])
                 for label, _, _ in MEASURES]
        why = ', '.join(f'{k} {n}' for k, n in sorted(s['lost_by'].items()))
        lines.append(f"| {name} | {s['n']} | {s['failed']} "
                     f"({100 * (s['failure_rate'] or 0):.1f} %) | {s['lost']}"
                     f"{f' ({why})' if why else ''} | " + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def report(out: Path, planned: Optional[int] = None) -> str:
    rows = [json.loads(line) for line in (out / 'results.jsonl').read_text().splitlines()
            if line.strip()]
    by_law: Dict[str, List] = {}
    by_case: Dict[str, List] = {}
    for r in rows:
        by_law.setdefault(f"law {r['law']}", []).append(r)
        by_case.setdefault(r['case'], []).append(r)
    walls = [r.get('wall_time_s') or 0.0 for r in rows]
    rate = 60.0 * len(rows) / sum(walls) if sum(walls) > 0 else float('nan')
    spec = json.loads((out / 'spec.json').read_text()).get('spec', {}) \
        if (out / 'spec.json').is_file() else {}
    n_plan = planned or len(spec.get('cases', [])) * int(spec.get('samples') or 0)
    dur = spec.get('duration')
    state = (f'{len(rows)} of {n_plan} samples finished' if n_plan else
             f'{len(rows)} samples finished') + (' (partial)' if n_plan and
                                                 len(rows) < n_plan else '')
    text = (f'# Robustness sweep {spec.get("name", out.name)}: distributions\n\n{state}; '
            f"duration {'the cases own' if dur is None else f'{dur:g} s'} per sample; "
            f'{rate:.2f} samples per minute of sample wall time. Lost: ran to the end but '
            f'above {100 * LOST_POS_M:g} cm RMS in position or {LOST_ATT_DEG:g}° RMS in an '
            f'attitude angle (what lost them in brackets).\n\n## Per law\n\n'
            f'{table({k: summary(v) for k, v in sorted(by_law.items())})}\n\n## Per case\n\n'
            f'{table({k: summary(v) for k, v in sorted(by_case.items())})}\n')
    (out / 'partial.md').write_text(text)
    return text


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='study_law_b.sh --robustness-report',
                                 description=__doc__.split('\n')[0])
    ap.add_argument('--robustness-report', dest='dir', required=True,
                    help='a sweep directory (scripts/sweep.sh --out DIR)')
    ns = ap.parse_args(argv)
    out = Path(ns.dir)
    if not (out / 'results.jsonl').is_file():
        return fail('study_law_b', f'{out}: no results.jsonl (not a sweep directory)')
    print(report(out))
    return 0


if __name__ == '__main__':
    sys.exit(main())
