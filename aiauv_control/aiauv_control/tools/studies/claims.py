"""The paper's Sec. V-D claims, judged on the suite's measured rows (``scripts/suite.sh``).

Every claim of Sec. V-D is listed, for each *set* of cases: a set pairs, per shape, a law-A
case (GSTA, Sec. III-A) with a law-B case (GSTA + HOSMO, Sec. III-B) by scenario name
(:data:`SETS`: the six shipped cases; Table II's printed HOSMO gains against the shipped law-A
cases). Each claim gets ``holds`` = ``yes`` | ``no`` | ``not judged`` (the run is too short
for the manoeuvre the claim is about) | ``not run`` (a case of the set has no row), the
measured figure, and a cause only where the run's own data measure one, else
``not explained``. The claims and how they are judged:

``tracking``
    "follows the given position and orientation very well for all three shapes", per law:
    every DOF's RMS after the transient within :data:`POS_TOL` / :data:`ATT_TOL` in every
    shape. A roll outside the tolerance in a shape whose ``T(q)`` has rank 5 in every tick
    and whose roll allocation error is the roll demand is explained by that measurement.
``theta``
    "some issues with following the theta reference in all cases", per law: pitch has the
    largest attitude RMS of the three in every shape (the pitch-moment allocation error,
    the paper's suspected cause via Fig. 6, is shown).
``psi100``
    "In the I-shape, there is also a transient deviation in psi after 100 s", per law: the
    max |yaw error| in the window after the schedule's first change is at least
    :data:`PSI_FACTOR` times the steady yaw RMS (after the transient, outside every change
    window).
``psi600``
    "a small deviation in psi at 600 s for all cases", per law: the same test in the window
    after the schedule's last change, in every shape.
``head``
    "oscillations in theta and psi in the C-shape with moving head", per law: the steady RMS
    of pitch and of yaw is larger with the moving head than in the C-shape.
``better``
    "an improvement in the performance when the HOSMO is used" (C-shapes): law B's summed RMS
    (position in cm + attitude in degrees) below law A's.
``forces_up``
    "when the HOSMO is used, higher thruster forces are used" (C-shapes): law B's thrust RMS
    (all thrusters, after the transient) and peak both above law A's.
``forces_down``
    "for the I-shape ... less force is used": law B's thrust RMS and peak both below law A's.
``i_worse``
    "making the performance in the I-shape when the HOSMO is used poorer": law B's summed RMS
    above law A's.
``below50``
    "for both control schemes the thruster forces used are below 50 N", per law: no tick with
    any thruster at the limit, and the unconstrained thrust (the allocator's pseudo-inverse
    of ``T(q)`` applied to the desired wrench, before any limit) below 50 N all run, in every
    shape. The produced thrust is clipped at 50 N by construction, so it cannot show this.
``alloc``
    Fig. 6, "a small deviation between the desired control input and [the one] from the
    thruster allocation", per law: the allocation error (desired minus achieved wrench,
    RMS over the six components after the transient) non-zero (above :data:`ZERO_WRENCH`,
    round-off of an exact allocation is ~1e-15) and small (at most :data:`SMALL_SHARE` of the
    desired wrench's), in every shape. Measured causes: rank of ``T(q)`` and saturation.

Claims about the whole schedule need the run to reach the end of the window after the
schedule's last change; ``psi100`` needs the window after the first change. The change times
come from each row's own windows (its scenario's schedule), none is hard-coded here.

Three claims need time series the suite's rows do not keep; ``scripts/study_law_b.sh
--review`` measures them and judges them with :func:`judge_theta_follow` (pitch error after
each pitch change: its first 5 s against 20-100 s later), :func:`judge_head_step` (base
attitude error in the 10 s after each head step against the rest of the head's periods) and
:func:`judge_sigma_floor` (sigma's steady RMS at h, h/2, h/4). The saturated fraction has one
definition everywhere (:data:`SATURATED_DEFINITION`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from aiauv_control.scenario import PAPER_LAWS
from aiauv_control.scenario import SHAPES as SHAPE_REGISTRY

SHAPES = tuple(SHAPE_REGISTRY)
C_SHAPES = ('c_shape', 'c_shape_moving_head')
LAWS = tuple(PAPER_LAWS.items())
POS = ('x', 'y', 'z')
ATT = ('roll', 'pitch', 'yaw')

POS_TOL = 0.05        # [m] position RMS after the transient ("very well", Figs. 4-5)
ATT_TOL = 2.0         # [deg] attitude RMS after the transient
#: A window's max |yaw error| at least this many times the steady yaw RMS is a transient
#: deviation: a stationary Gaussian error exceeds 5 RMS in a 50 s window of 5000 ticks with
#: probability < 0.3 %.
PSI_FACTOR = 5.0
#: [deg] attitude resolution of the claims: a tenth of the lab mocap's 0.2 deg noise, the
#: law-B study's floor; a deviation smaller than this, or a difference between two RMS
#: smaller than this, is not one (round-off alone moves law B's I-shape yaw by 1e-4 deg)
ATT_RES_DEG = 0.02
ZERO_WRENCH = 1e-9    # [N, N m] allocation error RMS at or below: zero (exact allocation)
SMALL_SHARE = 0.1     # [-] allocation error "small": RMS at most 10 % of the desired wrench's
THRUST_LIMIT_N = 50.0
NOT_EXPLAINED = 'not explained'


@dataclass(frozen=True)
class ClaimSet:
    """Cases whose claims are judged together: per shape, (law-A case, law-B case) names."""

    name: str
    title: str
    pairs: Dict[str, Tuple[str, str]]


SETS = (
    ClaimSet('defaults', 'the six shipped cases',
             {s: (f'{s}_gsta', f'{s}_gsta_hosmo') for s in SHAPES}),
    ClaimSet('table2', "law B with Table II's printed HOSMO gains (L = 0.1) against the "
             'shipped law-A cases', {s: (f'{s}_gsta', f'table2_{s}_gsta_hosmo') for s in SHAPES}),
)


# --------------------------------------------------------------------------------------------
# measured values of a row (None where absent)
# --------------------------------------------------------------------------------------------
def rms(r: Dict[str, Any], dof: str, block: Optional[str] = None) -> Optional[float]:
    """The RMS of ``dof``'s error in a row (of its ``block``, e.g. 'steady'; None: absent)."""
    m = r['metrics'] if block is None else (r['metrics'].get(block) or {})
    key = 'position_error_m' if dof in POS else 'attitude_error_deg'
    return ((m.get(key) or {}).get(dof) or {}).get('rms')


def _thrust(r: Dict[str, Any], key: str) -> Optional[float]:
    return (r['metrics'].get('thrust') or {}).get(key)


def _wrench_norm(block: Optional[Dict[str, Any]]) -> Optional[float]:
    """RMS over the six components (N and N m together) of a per-component stats block."""
    if not block:
        return None
    vals = [(v or {}).get('rms') for v in block.values()]
    return None if any(v is None for v in vals) else math.sqrt(sum(v * v for v in vals))


def score(r: Dict[str, Any]) -> Optional[float]:
    """Summed RMS: position in cm + attitude in degrees (the suite's comparison of laws);
    None if a DOF has no RMS."""
    v = {d: rms(r, d) for d in POS + ATT}
    if any(x is None for x in v.values()):
        return None
    return sum(100 * v[d] for d in POS) + sum(v[d] for d in ATT)


def run_span(r: Dict[str, Any]) -> float:
    """How long a row's run is after its first tick [s]."""
    m = r['metrics']
    return float(m.get('t_end', 0.0)) - float(m.get('t_start', 0.0))


def _not_judged(rows: Sequence[Dict[str, Any]], which: str) -> Optional[str]:
    """Why the rows are too short for a claim needing the window after the first or the last
    change of their schedule (``which`` = 'first' | 'last'); None if they are long enough."""
    for r in rows:
        ws = r['metrics'].get('windows') or []
        if not ws:
            continue
        w = ws[0] if which == 'first' else ws[-1]
        if w['complete']:
            continue
        end = run_span(r)
        if end < w['t_change']:
            return (f"not judged: run ends at {end:g} s, before the {which} change at "
                    f"{w['t_change']:g} s")
        return (f"not judged: run ends at {end:g} s, inside the {w['t_change']:g}–"
                f"{w['t_stop']:g} s window after the {which} change")
    return None


def _roll_unactuated(r: Dict[str, Any]) -> Optional[str]:
    """The measured reason a shape cannot track roll, if its data show one."""
    m = r['metrics']
    rank = m.get('thruster_rank') or {}
    dem = ((m.get('desired_wrench') or {}).get('tx') or {}).get('rms')
    err = ((m.get('allocation_error') or {}).get('tx') or {}).get('rms')
    if rank.get('max') is None or rank['max'] >= 6 or not dem or err is None:
        return None
    every = 'in every tick' if rank.get('min') == rank['max'] else 'or less in every tick'
    return (f"{r['name']}: T(q) has rank {rank['max']} {every} and the roll allocation "
            f'error is {err / dem:.2f} of the roll demand (RMS): roll is unactuated')


def _claim(cid: str, text: str, holds: str, measured: str, cause: str = '') -> Dict[str, str]:
    return dict(id=cid, claim=text, holds=holds, measured=measured,
                cause=cause if cause else ('' if holds != 'no' else NOT_EXPLAINED))


def _yes(ok: bool) -> str:
    return 'yes' if ok else 'no'


# --------------------------------------------------------------------------------------------
# the claims (the texts here; below, one function each judges it: (holds, measured[, cause]))
# --------------------------------------------------------------------------------------------
TEXT = {
    'tracking': lambda L: (f'law {L}: tracks in all three shapes (every DOF RMS <= '
                           f'{100 * POS_TOL:g} cm, <= {ATT_TOL:g}°)'),
    'theta': lambda L: f'law {L}: theta (pitch) is the hardest attitude DOF in every shape',
    'psi100': lambda L: (f'law {L}: I-shape, transient yaw deviation after the first change '
                         f'(max |yaw error| in its window >= {PSI_FACTOR:g}x the steady yaw '
                         f'RMS and >= {ATT_RES_DEG:g}°)'),
    'psi600': lambda L: (f'law {L}: yaw deviation after the last change in every shape (max '
                         f'|yaw error| in its window >= {PSI_FACTOR:g}x the steady yaw RMS and '
                         f'>= {ATT_RES_DEG:g}°)'),
    'head': lambda L: (f'law {L}: the moving head adds theta and psi oscillations (steady RMS '
                       f"of pitch and yaw above the C-shape's by more than {ATT_RES_DEG:g}°)"),
    'below50': lambda L: (f'law {L}: forces below {THRUST_LIMIT_N:g} N in every shape (no tick '
                          'at the limit; unconstrained T(q)^+ tau_d below the limit)'),
    'alloc': lambda L: (f'law {L}: Fig. 6, allocation error small but non-zero in every shape '
                        f'(RMS > {ZERO_WRENCH:g}, <= {100 * SMALL_SHARE:g} % of the desired '
                        'wrench)'),
    'better': lambda shape: f'{shape}: HOSMO (law B) better than law A (summed RMS, cm + deg)',
    'i_worse': lambda shape: f'{shape}: HOSMO (law B) worse than law A (summed RMS, cm + deg)',
    'forces_up': lambda shape: (f'{shape}: higher thruster force with the HOSMO (law B thrust '
                                "RMS and peak above law A's)"),
    'forces_down': lambda shape: (f'{shape}: less thruster force with the HOSMO (law B thrust '
                                  "RMS and peak below law A's)"),
}


def _tracking(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    bad, causes, worst_p, worst_a = [], [], (0.0, ''), (0.0, '')
    for shape, r in rows.items():
        for d in POS + ATT:
            v = rms(r, d)
            if v is None:
                bad.append(f'{shape} {d} n/a')
                continue
            if d in POS:
                worst_p = max(worst_p, (v, f'{shape} {d}'))
            else:
                worst_a = max(worst_a, (v, f'{shape} {d}'))
            if v > (POS_TOL if d in POS else ATT_TOL):
                bad.append(f'{shape} {d} ' + (f'{100 * v:.3g} cm' if d in POS else f'{v:.3g}°'))
                why = _roll_unactuated(r) if d == 'roll' else None
                causes.append(why or f'{shape} {d}: {NOT_EXPLAINED}')
    measured = (f'worst position RMS {100 * worst_p[0]:.3g} cm ({worst_p[1]}), worst attitude '
                f'RMS {worst_a[0]:.3g}° ({worst_a[1]})')
    if bad:
        measured = 'outside: ' + '; '.join(bad) + '; ' + measured
    return (_yes(not bad), measured, '; '.join(causes))


def _theta(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    parts, ok = [], True
    for shape, r in rows.items():
        v = {d: rms(r, d) for d in ATT}
        if any(x is None for x in v.values()):
            ok = False
            parts.append(f'{shape}: n/a')
            continue
        other = max(('roll', 'yaw'), key=lambda d: v[d])
        hardest = v['pitch'] >= v[other]
        ok &= hardest
        parts.append(f"{shape}: pitch {v['pitch']:.3g}° {'>=' if hardest else '<'} "
                     f'{other} {v[other]:.3g}°')
    ty = [x for x in (((r['metrics'].get('allocation_error') or {}).get('ty') or {}).get('rms')
                      for r in rows.values()) if x is not None]
    if ty:
        parts.append(f'pitch-moment allocation error RMS <= {max(ty):.2g} N·m')
    return (_yes(ok), '; '.join(parts))


def _window_ratio(r: Dict[str, Any], which: int) -> Tuple[Optional[float], Optional[float],
                                                            Dict[str, Any]]:
    """(max |yaw error| in the window, steady yaw RMS, the window) of change ``which``."""
    w = (r['metrics'].get('windows') or [])[which]
    return ((w['attitude_error_deg'].get('yaw') or {}).get('max'), rms(r, 'yaw', 'steady'), w)


def _ratio_text(peak: float, steady: float) -> Tuple[float, str]:
    ratio = math.inf if steady == 0.0 else peak / steady
    return ratio, f'{peak:.3g}° against steady RMS {steady:.3g}° ({ratio:.3g}x)'


def _psi100(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    r = rows['i_shape']
    if not r['metrics'].get('windows'):
        return ('not judged', 'the schedule has no change')
    peak, steady, w = _window_ratio(r, 0)
    if peak is None or steady is None:
        return ('not judged', 'no samples in the window or outside it')
    ratio, txt = _ratio_text(peak, steady)
    measured = f"i_shape: {txt} in {w['t_change']:g}–{w['t_stop']:g} s"
    c = rows.get('c_shape')
    if c is not None and c['metrics'].get('windows'):
        cp, cs, _ = _window_ratio(c, 0)
        if cp is not None and cs is not None:
            measured += f'; c_shape for comparison: {_ratio_text(cp, cs)[1]}'
    return (_yes(ratio >= PSI_FACTOR and peak >= ATT_RES_DEG), measured)


def _psi_last(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    parts, ok = [], True
    for shape, r in rows.items():
        if not r['metrics'].get('windows'):
            return ('not judged', f'{shape}: the schedule has no change')
        peak, steady, w = _window_ratio(r, -1)
        if peak is None or steady is None:
            ok = False
            parts.append(f'{shape}: n/a')
            continue
        ratio, txt = _ratio_text(peak, steady)
        ok &= ratio >= PSI_FACTOR and peak >= ATT_RES_DEG
        parts.append(f"{shape}: {txt} in {w['t_change']:g}–{w['t_stop']:g} s")
    return (_yes(ok), '; '.join(parts))


def _head(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    c, h = rows['c_shape'], rows['c_shape_moving_head']
    v = {(k, d): rms(r, d, 'steady') for k, r in (('c', c), ('h', h)) for d in ('pitch', 'yaw')}
    if any(x is None for x in v.values()):
        return ('not judged', 'no steady samples')
    ok = all(v[('h', d)] > v[('c', d)] + ATT_RES_DEG for d in ('pitch', 'yaw'))
    return (_yes(ok),
                  f"pitch {v[('h', 'pitch')]:.3g}° vs {v[('c', 'pitch')]:.3g}°, yaw "
                  f"{v[('h', 'yaw')]:.3g}° vs {v[('c', 'yaw')]:.3g}° (moving head vs C-shape)")


def _below50(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    parts, ok = [], True
    for shape, r in rows.items():
        sat = _thrust(r, 'saturated_tick_fraction')
        un = (r['metrics'].get('unconstrained_thrust') or {}).get('peak_N')
        if sat is None or un is None:
            ok = False
            parts.append(f'{shape}: n/a (thrust or desired wrench not recorded)')
            continue
        ok &= sat == 0.0 and un < THRUST_LIMIT_N
        parts.append(f"{shape}: produced peak {_thrust(r, 'peak_N'):.3g} N, at the limit in "
                     f'{100 * sat:.3g} % of ticks, unconstrained peak {un:.3g} N')
    return (_yes(ok), '; '.join(parts))


def _alloc(rows: Dict[str, Dict]) -> Tuple[str, ...]:
    parts, causes, ok = [], [], True
    for shape, r in rows.items():
        m = r['metrics']
        ae = m.get('allocation_error') or {}
        e, d = _wrench_norm(ae), _wrench_norm(m.get('desired_wrench'))
        if e is None or d is None:
            ok = False
            parts.append(f'{shape}: n/a')
            continue
        big = max(ae, key=lambda k: (ae[k] or {}).get('rms') or 0.0)
        nonzero, small = e > ZERO_WRENCH, e <= SMALL_SHARE * max(d, 1e-300)
        ok &= nonzero and small
        rank = (m.get('thruster_rank') or {})
        unr = m.get('unreachable_wrench') or {}
        # the error is the unactuated demand where the unreachable part makes most of it
        unactuated = (rank.get('max') is not None and rank['max'] < 6
                      and (_wrench_norm(unr) or 0.0) >= 0.5 * e)
        where = ''
        if nonzero:
            where = f', mostly {big}'
            dem = ((m.get('desired_wrench') or {}).get(big) or {}).get('rms')
            big_unr = (unr.get(big) or {}).get('rms') or 0.0
            if unactuated and dem and big_unr >= 0.5 * ((ae[big] or {}).get('rms') or 0.0):
                where += (f" = {(ae[big] or {}).get('rms', 0.0) / dem:.2f} of its demand, "
                          f"T(q) rank {rank['max']}")
        parts.append(f'{shape}: RMS {e:.2g} of {d:.3g} ({100 * e / d if d else 0.0:.2g} %)'
                     + where)
        sat = _thrust(r, 'saturated_tick_fraction')
        if not nonzero and rank.get('min') == 6 and sat == 0.0:
            causes.append(f'{shape}: T(q) has rank 6 in every tick and no thruster reached the '
                          'limit (measured): the allocation is exact')
        elif not (nonzero and small):
            why = []
            if sat:
                why.append(f'a thruster at the limit in {100 * sat:.3g} % of ticks')
            if unactuated:
                why.append(f'T(q) of rank {rank["max"]}, its unreachable demand most of the '
                           'error')
            causes.append(f'{shape}: ' + (', '.join(why) + ' (measured)' if why
                                          else NOT_EXPLAINED))
    return (_yes(ok), '; '.join(parts), '; '.join(causes))


def _compare(cid: str, a: Dict, b: Dict) -> Tuple[str, ...]:
    """Law B against law A in one shape: tracking (summed RMS) or thrust (RMS and peak)."""
    if cid in ('better', 'i_worse'):
        sa, sb = score(a), score(b)
        if sa is None or sb is None:
            return ('not judged', 'tracking RMS n/a')
        return (_yes(sb < sa if cid == 'better' else sb > sa),
                      f'A {sa:.3g}, B {sb:.3g}')
    ra, rb, pa, pb = (_thrust(a, 'rms_N'), _thrust(b, 'rms_N'), _thrust(a, 'peak_N'),
                      _thrust(b, 'peak_N'))
    if None in (ra, rb, pa, pb):
        return ('not judged', 'thrust not recorded')
    ok = (rb > ra and pb > pa) if cid == 'forces_up' else (rb < ra and pb < pa)
    return (_yes(ok), f'RMS A {ra:.3g} N, B {rb:.3g} N; peak A {pa:.3g} N, '
                  f'B {pb:.3g} N')


# --------------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------------
_PER_LAW = (('tracking', _tracking, 'last'), ('theta', _theta, 'last'),
            ('psi100', _psi100, 'first'), ('psi600', _psi_last, 'last'),
            ('head', _head, 'last'), ('below50', _below50, 'last'), ('alloc', _alloc, 'last'))
_SHAPES_OF = {'psi100': ('i_shape',), 'head': C_SHAPES}
#: Rows a claim shows for comparison when they were run (not required).
_OPTIONAL = {'psi100': ('c_shape',)}
_PAIRWISE = (('better', C_SHAPES), ('forces_up', C_SHAPES), ('forces_down', ('i_shape',)),
             ('i_worse', ('i_shape',)))


def _finished(c: Dict[str, str], cs: ClaimSet, rows: Sequence[Dict], need: str,
              causes: Dict[str, str]) -> Dict[str, str]:
    """Claim ``c`` of set ``cs``: not judged on rows that have not seen the manoeuvre, a
    failure's cause from ``causes`` where the rows do not explain it."""
    c['set'] = cs.name
    nj = _not_judged(rows, need)
    if nj is not None:      # never a yes/no on a run that has not seen the manoeuvre
        # the figures of a whole-run claim so far; a window not reached has none
        so_far = (need == 'last' and c['holds'] in ('yes', 'no')
                  and 'n/a' not in c['measured'])
        c.update(holds='not judged', cause='',
                 measured=nj + (f"; so far: {c['measured']}" if so_far else ''))
    if c['holds'] == 'no' and c['cause'] == NOT_EXPLAINED and causes.get(c['id']):
        c['cause'] = causes[c['id']]
    return c


def _set_claims(cs: ClaimSet, by: Dict[str, Dict[str, Any]],
                causes: Dict[str, str]) -> List[Dict[str, str]]:
    out: List[Dict[str, str]] = []

    def finish(c: Dict[str, str], rows: Sequence[Dict], need: str) -> None:
        out.append(_finished(c, cs, rows, need, causes))

    def not_run(cid: str, text: str, names: Sequence[str]) -> bool:
        """Claim ``cid`` is not run if a row of ``names`` is missing (appended then)."""
        missing = [n for n in names if n not in by]
        if missing:
            out.append(dict(_claim(cid, text, 'not run', 'no row for ' + ', '.join(missing)),
                            set=cs.name))
        return bool(missing)

    for law_i, (_, L) in enumerate(LAWS):
        for cid, fn, need in _PER_LAW:
            shapes = _SHAPES_OF.get(cid, SHAPES)
            text = TEXT[cid](L)
            if not_run(cid, text, [cs.pairs[s][law_i] for s in shapes]):
                continue
            rows = {s: by[cs.pairs[s][law_i]] for s in shapes + tuple(
                o for o in _OPTIONAL.get(cid, ()) if cs.pairs[o][law_i] in by)}
            finish(_claim(cid, text, *fn(rows)), list(rows.values()), need)
    for cid, shapes in _PAIRWISE:
        for shape in shapes:
            if not_run(cid, TEXT[cid](shape), cs.pairs[shape]):
                continue
            a, b = (by[n] for n in cs.pairs[shape])
            finish(_claim(cid, TEXT[cid](shape), *_compare(cid, a, b)), [a, b], 'last')
    return out


def check_claims(rows: Sequence[Dict[str, Any]], sets: Sequence[ClaimSet] = SETS,
                 causes: Optional[Dict[str, str]] = None) -> List[Dict[str, str]]:
    """Every Sec. V-D claim for every set (see the module docstring).

    Parameters
    ----------
    rows : sequence of dict
        ``{'name': scenario name, 'metrics': summary/report tracking dict, ...}``; a set
        finds its cases by name, so any list of (case name, row) works.
    sets : sequence of ClaimSet
    causes : dict, optional
        ``claim id -> cause`` measured elsewhere (e.g. a study's runs), used for a claim that
        does not hold and that the rows themselves do not explain.

    Returns
    -------
    list of dict
        ``set``, ``id``, ``claim``, ``holds`` (yes | no | not judged | not run), ``measured``,
        ``cause``.
    """
    by = {r['name']: r for r in rows}
    return [c for cs in sets for c in _set_claims(cs, by, causes or {})]


def headline(claims: Sequence[Dict[str, str]], set_name: str) -> str:
    """``defaults: 12 of 22 claims hold, 6 do not, 4 not judged`` for one set."""
    c = [x for x in claims if x['set'] == set_name]
    n = {k: sum(x['holds'] == k for x in c) for k in ('yes', 'no', 'not judged', 'not run')}
    text = f"{set_name}: {n['yes']} of {len(c)} claims hold, {n['no']} do not"
    return text + ''.join(f', {n[k]} {k}' for k in ('not judged', 'not run') if n[k])


def claims_markdown(claims: Sequence[Dict[str, str]], sets: Sequence[ClaimSet] = SETS
                    ) -> List[str]:
    """One table per set, each under its headline."""
    L: List[str] = []
    for cs in sets:
        L += [f'### {cs.name}: {cs.title}', '', f'**{headline(claims, cs.name)}.**', '',
              f'{SATURATED_DEFINITION}.', '',
              '| claim | holds | measured | cause (measured) |', '|---|---|---|---|']
        L += [f"| {c['claim']} | {'**no**' if c['holds'] == 'no' else c['holds']} | "
              f"{c['measured']} | {c['cause'] or '—'} |" for c in claims if c['set'] == cs.name]
        L.append('')
    return L


# --------------------------------------------------------------------------------------------
# claims measured on time series (scripts/study_law_b.sh --review: its runs' measures)
# --------------------------------------------------------------------------------------------
#: The one definition of the saturated fraction in every table: the share of control ticks
#: (after the transient) in which any thruster is at the limit.
SATURATED_DEFINITION = ('saturated fraction = share of control ticks after the transient with '
                        'any thruster at the limit')
PITCH_FOLLOW_MAX = 0.2    # late pitch RMS <= 0.2 x its RMS while the reference moves: followed
#: [deg] a late pitch RMS below this is followed whatever the ratio (a tenth of the lab mocap's
#: 0.2 deg noise, the law-B study's floor: a law that never lost pitch has no transient to beat)
PITCH_FOLLOW_FLOOR_DEG = ATT_RES_DEG
HEAD_RATIO_MIN = 2.0      # base error locked to the head's steps >= 2 x between them
#: sigma's floor "as the discretisation predicts": non-zero at every h (above round-off) and
#: falling with h at a log-log slope of at least 1 (the GSTA's sampled accuracy is O(h^2) in
#: sigma for an exact derivative; 1 leaves room for the observer's own O(h) lag)
SIGMA_ZERO = 1e-12
SIGMA_SLOPE_MIN = 1.0

REVIEW_TEXT = {
    'theta_follow': lambda L: (f'law {L}: theta is followed once the allocation has time '
                               f'(pitch error RMS 20-100 s after the reference has made '
                               f'90 % of each pitch move <= {PITCH_FOLLOW_MAX:g}x its RMS from '
                               f'the change to 5 s after that, or below '
                               f'{PITCH_FOLLOW_FLOOR_DEG:g}°)'),
    'head_step': lambda L: (f'law {L}: the moving head\'s oscillations are in step with the '
                            f"head (pitch or yaw RMS in the 10 s after the head's steps >= "
                            f'{HEAD_RATIO_MIN:g}x between them)'),
    'sigma_floor': lambda L: (f'law {L}: sigma is never exactly zero, its steady floor falls '
                              f'with the control period h (RMS > {SIGMA_ZERO:g} at h, h/2, h/4; '
                              f'log-log slope >= {SIGMA_SLOPE_MIN:g})'),
}


def judge_theta_follow(rows: Sequence[Dict[str, Any]], law: str) -> Dict[str, str]:
    """``rows``: runs with ``pitch_follow`` = [{t, early_deg, late_deg}, ...] (one per pitch
    change, ``law_b_review.pitch_follow``: early = while the reference moves, late = once the
    allocation has had time); holds when every change's late RMS is at most
    :data:`PITCH_FOLLOW_MAX` x its early RMS."""
    parts, ok, n = [], True, 0
    for r in rows:
        for w in r.get('pitch_follow') or []:
            n += 1
            ratio = w['late_deg'] / w['early_deg'] if w['early_deg'] > 0 else math.inf
            ok &= ratio <= PITCH_FOLLOW_MAX or w['late_deg'] <= PITCH_FOLLOW_FLOOR_DEG
            parts.append(f"{r['shape']} {w['t']:g} s: {w['early_deg']:.3g}° -> "
                         f"{w['late_deg']:.3g}° ({ratio:.2g}x)")
    if not n:
        return _claim('theta_follow', REVIEW_TEXT['theta_follow'](law), 'not judged',
                      'no run reaches 20 s after a pitch move is done')
    return _claim('theta_follow', REVIEW_TEXT['theta_follow'](law), _yes(ok), '; '.join(parts))


def judge_head_step(row: Optional[Dict[str, Any]], law: str) -> Dict[str, str]:
    """``row``: the moving-head run with ``head_locked`` = {locked, between: [roll, pitch,
    yaw RMS deg]... as pitch, yaw}; holds when pitch or yaw is at least :data:`HEAD_RATIO_MIN`
    times larger in the locked windows."""
    text = REVIEW_TEXT['head_step'](law)
    h = None if row is None else row.get('head_locked')
    if not h or not h.get('n_windows'):
        return _claim('head_step', text, 'not judged', 'no head step away from a reference change')
    ratios = [lk / bt if bt > 0 else math.inf for lk, bt in zip(h['locked'], h['between'])]
    ok = max(ratios) >= HEAD_RATIO_MIN
    return _claim('head_step', text, _yes(ok), ', '.join(
        f'{d} {lk:.3g}° vs {bt:.3g}° ({q:.2g}x)' for d, lk, bt, q in
        zip(('pitch', 'yaw'), h['locked'], h['between'], ratios)) +
        f" ({h['n_windows']} head steps)")


def judge_sigma_floor(by_h: Sequence[Tuple[float, float]], by_dt: Sequence[Tuple[float, float]],
                      law: str) -> Dict[str, str]:
    """``by_h``: (h [s], sigma's steady RMS) at several control periods; ``by_dt``: the same
    against the plant's step at one h (shown: the floor must not follow it)."""
    text = REVIEW_TEXT['sigma_floor'](law)
    if len(by_h) < 2:
        return _claim('sigma_floor', text, 'not judged', 'fewer than two control periods')
    h, v = np.array([a for a, _ in by_h]), np.array([b for _, b in by_h])
    nonzero = bool((v > SIGMA_ZERO).all())
    slope = float(np.polyfit(np.log(h), np.log(np.maximum(v, 1e-300)), 1)[0])
    meas = ', '.join(f'h {a:g} s: {b:.3g}' for a, b in by_h) + f'; slope {slope:.2f}'
    if by_dt:
        meas += '; plant step ' + ', '.join(f'{a:g} s: {b:.3g}' for a, b in by_dt)
    return _claim('sigma_floor', text, _yes(nonzero and slope >= SIGMA_SLOPE_MIN), meas)
