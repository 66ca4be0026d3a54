"""The post-flight report of a fleet: every route's log judged by ``report.analyse`` against
its own route, then combined.

Each route of a ``FleetPlan`` is reported alone, as a single flight against its vehicle's plan
(its K, entries, missed disks, speed against its own V_max and time against its own T); a route
without a log is *not flown* (K 0, every planned disk missed). The fleet's K, weight and MSE count
every sensor entered by any vehicle once, whoever entered it; a sensor entered by a vehicle whose
route did not plan it is named (``off_route``) and still counts.

Separation flown: vehicles of a fleet that fly at once (not sorties, which fly one after
another) are compared on UTC, the one clock their logs share (``Track.utc_s``: a ground
station's reception time or the autopilot's GPS time). Each log's vehicle times are mapped to UTC
by the straight line fitted to its samples (``utc_clock``; its slope is 1/speedup for a sped-up
simulator logged on the ground), each vehicle counts from its departure to the end of its log
(its landing, where ``fly`` and the autopilot stop logging), and two vehicles flew at once where
those spans overlap. The smallest horizontal distance between two such vehicles at equal times,
positions linear between samples, is ``min_separation_m``, judged against the plan's
(``FleetPlan.stats``, each route flown at V_max from a common departure) less
``SEPARATION_TOL_M``.
"""

from __future__ import annotations

import html
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mavplan import report
from mavplan.errors import InputError
from mavplan.flightlog import Track
from mavplan.planning.fleet import SEPARATION_WARN_M, FleetPlan, closest_approach

SEPARATION_TOL_M = 5.0
"""Flown separation below the planned one by no more than this (m) still keeps the plan: the
vehicles' position estimates and the clocks that line their logs up are not exact."""


def utc_clock(track: Track) -> tuple[float, float, float] | None:
    """The straight line UTC ≈ a + b·t_s through the track's samples that carry UTC: (a in
    UNIX s, b in UTC s per vehicle s, RMS residual in s); None with fewer than two such samples
    at different times."""
    known = np.isfinite(track.utc_s)
    t, u = track.t_s[known], track.utc_s[known]
    if len(t) < 2 or t[-1] == t[0]:
        return None
    tc, uc = t - t.mean(), u - u.mean()
    b = float(tc @ uc / (tc @ tc))
    a = float(u.mean() - b * t.mean())
    rms = float(np.sqrt(np.mean((uc - b * tc) ** 2)))
    return a, b, rms


def _utc_text(utc_s: float) -> str:
    """UNIX seconds as "2026-12-22 09:32:10.5 UTC"."""
    whole = math.floor(utc_s)
    return (
        time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(whole)) + f".{int((utc_s - whole) * 10)} UTC"
    )


def _separation(
    fleet: FleetPlan, tracks: Mapping[str, Track], departures: Mapping[str, float]
) -> dict[str, Any]:
    """The report's separation keys (see module doc) of the departed vehicles ``departures``
    (id → vehicle time s of departure)."""
    planned = fleet.stats.get("min_separation_m")
    doc: dict[str, Any] = {
        "min_separation_planned_m": planned,
        "min_separation_m": None,
        "min_separation_between": None,
        "min_separation_at_utc_s": None,
        "separation_kept": None,
        "separation_notes": [],
    }
    notes = doc["separation_notes"]
    if fleet.scenario.sorties:
        notes.append("sorties fly one after another: no separation")
        return doc
    timed: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # id → (UTC s, ENU m) in the air
    for vid in fleet.ids:
        if vid not in departures:
            continue
        track = tracks[vid]
        clock = utc_clock(track)
        if clock is None:
            notes.append(f"{vid}: {track.source} holds no UTC time: not compared")
            continue
        a, b, _ = clock
        air = track.t_s >= departures[vid]
        route = fleet.routes[fleet.ids.index(vid)]
        timed[vid] = (a + b * track.t_s[air], report.track_enu(track, route)[air])
    best: tuple[float, str, str, float] | None = None
    ids = list(timed)
    for i, va in enumerate(ids):
        for vb in ids[i + 1 :]:
            (ua, pa), (ub, pb) = timed[va], timed[vb]
            lo, hi = max(ua[0], ub[0]), min(ua[-1], ub[-1])
            if hi <= lo:
                notes.append(f"{va} and {vb} did not fly at once")
                continue
            t = np.union1d(ua[(ua >= lo) & (ua <= hi)], ub[(ub >= lo) & (ub <= hi)])
            t = np.union1d(t, [lo, hi])
            d = np.column_stack(
                [np.interp(t, ua, pa[:, k]) - np.interp(t, ub, pb[:, k]) for k in (0, 1)]
            )
            gap, at = closest_approach(t, d)
            if best is None or gap < best[0]:
                best = (gap, va, vb, at)
    if best is None:
        return doc
    gap, va, vb, at = best
    doc.update(
        min_separation_m=round(gap, 3),
        min_separation_between=[va, vb],
        min_separation_at_utc_s=round(at, 3),
        separation_kept=None if planned is None else gap >= planned - SEPARATION_TOL_M,
    )
    return doc


def analyse_fleet(tracks: Mapping[str, Track], fleet: FleetPlan) -> dict[str, Any]:
    """The fleet's report.json document (see module doc) for the logs ``tracks`` (route id →
    Track; a route without one is not flown). InputError for an id the fleet has not."""
    unknown = [vid for vid in tracks if vid not in fleet.ids]
    if unknown:
        raise InputError(
            f"no route {unknown[0]!r} in the fleet plan (its routes: {', '.join(fleet.ids)})"
        )
    if not tracks:
        raise InputError(f"no flight log for any route ({', '.join(fleet.ids)})")
    sc = fleet.scenario
    sections, departures = [], {}
    entered_by: dict[str, list[str]] = {}
    for vid, route in zip(fleet.ids, fleet.routes, strict=True):
        if vid not in tracks:
            sections.append(_not_flown(vid, route))
            continue
        track = tracks[vid]
        doc, t_departure = report.analyse_departure(track, route)
        sections.append({"id": vid, **doc})
        if t_departure is not None:
            departures[vid] = t_departure
        for sid in doc["flown"]:
            entered_by.setdefault(sid, []).append(vid)
    entered_by = {sid: entered_by[sid] for sid in sorted(entered_by, key=sc.ids.index)}
    planned = list(fleet.visited)
    flown = list(entered_by)
    weight = dict(zip(sc.ids, sc.weights.tolist(), strict=True))
    off_route: dict[str, list[str]] = {}
    for s in sections:
        for sid in s["extra"]:
            off_route.setdefault(sid, []).append(s["id"])
    doc = {
        "scenario": sc.name,
        "method": fleet.method,
        "n": sc.n,
        "vehicles": list(fleet.ids),
        "sorties": sc.sorties,
        "k_planned": fleet.k,
        "k_flown": len(flown),
        "weight_planned": round(fleet.weight, 9),
        "weight_flown": round(sum(weight[sid] for sid in flown), 9),
        "planned": planned,
        "flown": flown,
        "missed": [sid for sid in planned if sid not in entered_by],
        "extra": [sid for sid in flown if sid not in set(planned)],
        "entered_by": entered_by,
        "off_route": off_route,
        "not_flown": [s["id"] for s in sections if s["source"] is None],
        "mse_planned": report.mse_of(fleet, planned),
        "mse": report.mse_of(fleet, flown),
        **_separation(fleet, tracks, departures),
        "clocks": {
            vid: None
            if (c := utc_clock(tracks[vid])) is None
            else {"utc_s_per_vehicle_s": round(c[1], 9), "rms_s": round(c[2], 6)}
            for vid in fleet.ids
            if vid in tracks
        },
        "routes": sections,
    }
    doc["warnings"] = _warnings(doc)
    return doc


def _not_flown(vid: str, route) -> dict[str, Any]:
    """A route section for a route without a log."""
    planned = list(route.visited)
    return {
        "id": vid,
        "source": None,
        "k_planned": route.k,
        "k_flown": 0,
        "weight_planned": round(route.weight, 9),
        "weight_flown": 0.0,
        "planned": planned,
        "flown": [],
        "missed": planned,
        "extra": [],
        "v_max_m_s": route.scenario.uav.v_max_m_s,
        "flight_time_budget_s": route.scenario.uav.flight_time_s,
    }


def _warnings(doc: dict[str, Any]) -> list[str]:
    """Each route's warnings (named by its id) and a separation flown below the plan's or
    below SEPARATION_WARN_M."""
    out = [f"{s['id']}: {w}" for s in doc["routes"] for w in s.get("warnings", ())]
    gap, planned = doc["min_separation_m"], doc["min_separation_planned_m"]
    if gap is not None and (doc["separation_kept"] is False or gap < SEPARATION_WARN_M):
        a, b = doc["min_separation_between"]
        limit = f"the planned {planned:.1f} m" if doc["separation_kept"] is False else ""
        limit = limit or f"{SEPARATION_WARN_M:g} m"
        out.append(f"{a} and {b} flew {gap:.1f} m apart, closer than {limit}")
    return out


# --------------------------------------------------------------------------- writing


def _route_text(s: dict[str, Any]) -> str:
    """One route's section in a line."""
    if s["source"] is None:
        return f"not flown (no log): 0 of {s['k_planned']} planned"
    text = (
        f"K = {s['k_flown']} of {s['k_planned']}, weight {s['weight_flown']:g} of "
        f"{s['weight_planned']:g}, max {s['max_ground_speed_m_s']:.2f} m/s (V_max "
        f"{s['v_max_m_s']:g})"
    )
    if not s["departed"]:
        text += ", never departed"
    else:
        text += f", {s['flight_time_s']:.1f} s of T = {s['flight_time_budget_s']:g} s"
        text += "" if s["reached_end"] else " (never reached the end point)"
    if s["missed"]:
        text += ", missed " + ", ".join(f"{k} by {d:.1f} m" for k, d in s["missed_by_m"].items())
    if s["extra"]:
        text += f", entered {', '.join(s['extra'])} (not on its route)"
    return text


def _separation_text(r: dict[str, Any]) -> str:
    planned = r["min_separation_planned_m"]
    said = "" if planned is None else f", planned {planned:.1f} m"
    if r["min_separation_m"] is None:
        return "; ".join(r["separation_notes"]) or "none flown at once"
    a, b = r["min_separation_between"]
    return (
        f"{r['min_separation_m']:.1f} m flown ({a} and {b}, at "
        f"{_utc_text(r['min_separation_at_utc_s'])}){said}"
    )


def fleet_summary(r: dict[str, Any]) -> str:
    """A few lines for the terminal: the fleet, a line per route, the MSE and separation."""
    lines = [
        f"fleet      {len(r['vehicles'])} routes: K = {r['k_flown']} of {r['k_planned']} planned "
        f"({r['n']} sensors), weight {r['weight_flown']:g} of {r['weight_planned']:g}",
        f"missed     {', '.join(r['missed'])}" if r["missed"] else "missed     none",
    ]
    if r["off_route"]:
        lines.append(
            "off route  "
            + ", ".join(f"{sid} by {', '.join(v)}" for sid, v in r["off_route"].items())
            + " (entered, not on that vehicle's route; counted once)"
        )
    lines += [f"{s['id']:<10} {_route_text(s)}" for s in r["routes"]]
    lines.append("MSE        " + ("inf" if r["mse"] is None else f"{r['mse']:.6g}"))
    lines.append("separation " + _separation_text(r))
    lines += [f"warning    {w}" for w in r["warnings"]]
    return "\n".join(lines)


def _html(r: dict[str, Any], png: bytes) -> str:
    rows = [
        ("scenario", f"{r['scenario']} ({r['method']}, {len(r['vehicles'])} routes)"),
        ("SNs collected", f"{r['k_flown']} flown / {r['k_planned']} planned of {r['n']}"),
        ("weight collected", f"{r['weight_flown']:g} flown / {r['weight_planned']:g} planned"),
        ("missed", ", ".join(r["missed"]) or "none"),
        (
            "off route",
            ", ".join(f"{s} by {', '.join(v)}" for s, v in r["off_route"].items()) or "none",
        ),
        ("not flown", ", ".join(r["not_flown"]) or "none"),
        ("MSE", "inf" if r["mse"] is None else f"{r['mse']:.6g}"),
        ("separation", _separation_text(r)),
        *(("warning", w) for w in r["warnings"]),
    ]
    vehicles = report.html_rows(
        [
            (s["id"], _route_text(s) + ("" if s["source"] is None else f"; log {s['source']}"))
            for s in r["routes"]
        ]
    )
    entries = "\n".join(
        f"<tr><td>{html.escape(sid)}</td><td>{html.escape(s['id'])}</td><td>{t:.1f}</td></tr>"
        for s in r["routes"]
        for sid, t in s.get("entries", {}).items()
    )
    return report.html_page(
        f"Fleet flight report: {r['scenario']}",
        "each route's planned path and flown track over the sensor disks",
        png,
        f"<table>\n{report.html_rows(rows)}\n</table>\n<h2>Routes</h2>\n<table>\n{vehicles}\n"
        "</table>\n<h2>Entry times (s after the vehicle's departure)</h2>\n"
        f"<table><tr><th>SN</th><th>vehicle</th><th>t / s</th></tr>\n{entries}\n</table>\n",
    )


def write_fleet_report(
    tracks: Mapping[str, Track], fleet: FleetPlan, out_dir: str | Path
) -> dict[str, Any]:
    """Analyse and write ``report.json``, ``report.png`` and a self-contained ``report.html``
    into ``out_dir`` (each atomically); returns the report document."""
    from mavplan import plots
    from mavplan.ioutil import write_json_atomic, write_text_atomic

    out = Path(out_dir)
    doc = analyse_fleet(tracks, fleet)
    flown = {
        vid: report.track_enu(tracks[vid], route)
        for vid, route in zip(fleet.ids, fleet.routes, strict=True)
        if vid in tracks
    }
    write_json_atomic(out / "report.json", doc)
    png = plots.save_fleet_report_figure(fleet, flown, doc, out / "report.png")
    write_text_atomic(out / "report.html", _html(doc, png.read_bytes()))
    return doc
