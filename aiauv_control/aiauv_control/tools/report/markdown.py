"""The ``report.md`` of :func:`aiauv_control.tools.report.recording.make_report`: the metrics dict
as Markdown tables (tracking, reference-change windows, thrust, the desired wrench against T(q),
allocation error, the EKF's outlier gate, estimator and joint errors, counters, topics)."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from aiauv_control.tools.report import metrics as M


def _fmt(v: Optional[float], digits: int = 4) -> str:
    return '—' if v is None else f'{v:.{digits}g}'


def _stats_table(title: str, stats: Dict[str, Dict[str, Optional[float]]], unit: str) -> List[str]:
    return ([f'| {title} | RMS [{unit}] | max [{unit}] |', '|---|---|---|']
            + [f"| {k} | {_fmt(s['rms'])} | {_fmt(s['max'])} |" for k, s in stats.items()] + [''])


def _pose_tables(block: Dict[str, Any]) -> List[str]:
    """The position [m] and attitude [deg] tables of a block of tracking statistics."""
    return (_stats_table('position', block['position_error_m'], 'm')
            + _stats_table('attitude', block['attitude_error_deg'], 'deg'))


def _error_row(label: str, errors: Dict[str, Any], stat: str) -> str:
    """A row of the windows table: ``stat`` ('max', 'rms') of the position errors [mm] and
    the attitude errors [deg] of ``errors``."""
    p, a = errors['position_error_m'], errors['attitude_error_deg']
    return (f'| {label} | '
            + ' | '.join(_fmt(None if p[d][stat] is None else 1000 * p[d][stat], 3)
                         for d in M.POSITION_NAMES) + ' | '
            + ' | '.join(_fmt(a[d][stat], 3) for d in M.ATTITUDE_NAMES) + ' |')


def _windows_lines(tr: Dict[str, Any]) -> List[str]:
    """Max error in the window after each reference change, and the steady RMS."""
    ws = [w for w in tr.get('windows') or [] if w['samples']]
    if not ws:
        return []
    L = ['## Around the reference changes', '',
         'Max |error| in the window after each change; "steady": RMS after the transient '
         'outside every window.', '',
         '| window [s] | ' + ' | '.join(f'{d} [mm]' for d in M.POSITION_NAMES) + ' | '
         + ' | '.join(f'{d} [deg]' for d in M.ATTITUDE_NAMES) + ' |', '|---' * 7 + '|']
    L += [_error_row(f"{w['t_change']:g}–{w['t_stop']:g}" + ('' if w['complete'] else ' (cut)'),
                     w, 'max') for w in ws]
    st = tr.get('steady') or {}
    if st.get('samples'):
        L.append(_error_row('steady (RMS)', st, 'rms'))
    return L + ['']


def _wrench_table(tr: Dict[str, Any]) -> List[str]:
    """Desired, unreachable and allocation-error wrench per component (RMS after the transient)."""
    dw, uw = tr.get('desired_wrench') or {}, tr.get('unreachable_wrench') or {}
    ae = tr.get('allocation_error') or {}
    L = ['| component | desired RMS | unreachable by T(q) RMS | allocation error RMS |',
         '|---|---|---|---|']
    L += [f"| {k} | {_fmt((dw.get(k) or {}).get('rms'))} | "
          f"{_fmt((uw.get(k) or {}).get('rms'))} | {_fmt((ae.get(k) or {}).get('rms'))} |"
          for k in M.WRENCH_NAMES]
    return L + ['', 'N or N·m. "Unreachable": the part of the desired wrench outside the range of '
                'T(q) (unactuated directions), which no allocation can produce.', '']


def _scenario_lines(meta: Dict[str, Dict[str, str]]) -> List[str]:
    """The scenario's metadata as a table, then the seed and provenance."""
    L = ['## Scenario', '']
    scen = meta.get('scenario')
    if scen:
        L += ['| key | value |', '|---|---|'] + [f'| {k} | `{v}` |' for k, v in
                                                  sorted(scen.items())] + ['']
    else:
        L += ['(no `scenario` metadata in the recording)', '']
    for name in ('seed', 'provenance'):
        if name in meta:
            items = ', '.join(f'{k}={v}' for k, v in sorted(meta[name].items())
                              if not k.startswith('version.'))
            L += [f'- **{name}**: {items}']
    return L


def _tracking_lines(tr: Dict[str, Any]) -> List[str]:
    """Tracking error, thrust, the desired wrench against T(q) and the allocation error."""
    L = ['## Tracking error', '',
         f"Ticks {tr['t_start']:.3f}–{tr['t_end']:.3f} s, {tr['samples']} samples "
         'after the transient. Attitude error = roll, pitch, yaw of R_dᵀR.', ''] + _pose_tables(tr)
    L += _windows_lines(tr)
    th = tr.get('thrust')
    if th:
        sat, sat_t = th['saturated_fraction'], th.get('saturated_tick_fraction')
        L += ['## Thrust', '', f"Peak |thrust| {_fmt(th['peak_N'])} N (after the transient "
              f"{_fmt(th['peak_after_transient_N'])} N), RMS {_fmt(th.get('rms_N'))} N "
              f"after the transient; at the ±{th['limit_N']:g} N limit "
              f"{_fmt(100 * sat if sat is not None else None)}"
              ' % of the thruster samples, '
              f"{_fmt(100 * sat_t if sat_t is not None else None)} % of the ticks (any "
              'thruster).', '']
        if th.get('total_variation_N_per_s') is not None:
            hf = th.get('hf_power_share')
            L += [f"Chattering after the transient: total variation "
                  f"{_fmt(th['total_variation_N_per_s'])} N/s a thruster (worst "
                  f"{_fmt(th['total_variation_max_N_per_s'])} N/s); "
                  f"{_fmt(100 * hf if hf is not None else None)} % of the thrust power above "
                  f"{th['corner_hz']:g} Hz.", '']
    un = tr.get('unconstrained_thrust')
    if un:
        rk = tr.get('thruster_rank') or {}
        L += ['## Desired wrench against T(q)', '',
              'Unconstrained thrust (the allocator\'s pseudo-inverse of T(q), relative '
              f"cut-off {un['rank_rel_tol']:g}, before any limit): peak "
              f"{_fmt(un['peak_N'])} N (after the transient "
              f"{_fmt(un['peak_after_transient_N'])} N), above {un['limit_N']:g} N in "
              f"{_fmt(100 * un['over_limit_tick_fraction'])} % of the ticks. "
              f"Rank of T(q): {rk.get('min')}–{rk.get('max')}.", ''] + _wrench_table(tr)
    if tr.get('allocation_error'):
        L += ['## Allocation error', ''] + _stats_table('component', tr['allocation_error'],
                                                        'N or N·m')
    return L


def markdown(src: Path, meta: Dict[str, Dict[str, str]], result: Dict[str, Any],
             figures: List[Tuple[str, str]], notes: List[str]) -> str:
    """``report.md`` of the recording ``src`` (metadata ``meta``, metrics ``result``)."""
    L = ([f'# Report: `{src.name}`', ''] + _scenario_lines(meta)
         + ['', f"Transient left out of RMS/max: {result['transient_s']:g} s.", ''])
    tr = result.get('tracking')
    if tr:
        L += _tracking_lines(tr)
    if result.get('estimation'):
        L += ['## Estimator error (estimate − ground truth)', ''] + _pose_tables(
            result['estimation'])
    eo = result.get('ekf_outliers')
    L += ['## EKF outlier gate', ''] + (
        [f"{eo['rejected_outlier']} of {eo['poses']} mocap poses rejected as outliers "
         f"({_fmt(100 * eo['share'] if eo['share'] is not None else None)} %)."]
        if eo else ['No EKF in this run (no `rejected_outlier` counter).']) + ['']
    if result.get('joint_error_deg'):
        L += ['## Joint tracking error', ''] + _stats_table('joint', result['joint_error_deg'],
                                                            'deg')
    # the figures: their list, then the figures themselves
    L += (['## Figures', ''] + [f'- [{title}]({f})' for title, f in figures] + ['']
          + [f'![{title}]({f})' for title, f in figures] + [''])
    if notes:
        L += ['## Notes', ''] + [f'- {n}' for n in notes] + ['']
    if result.get('counters'):
        L += ['## Node counters (last `/diagnostics` of each node)', '',
              '| node | counters |', '|---|---|'] + [
            f"| `{n}` | {', '.join(f'{k} {v}' for k, v in sorted(c.items()))} |"
            for n, c in sorted(result['counters'].items())] + ['']
    if result.get('gaps'):
        L += ['## Gaps in the recording (a node or the recorder down)', '',
              '| topic | from [s] | length [s] |', '|---|---|---|'] + [
            f"| `{g['topic']}` | {g['from_s']:g} | {g['length_s']:g} |"
            for g in result['gaps']] + ['']
    L += ['## Messages per topic', '', '| topic | messages |', '|---|---|'] + [
        f'| `{t}` | {n} |' for t, n in result['topics'].items()] + ['']
    return '\n'.join(L)
