"""Post-flight coverage report: which disks a flown track really entered, judged by the referee.

Pure functions over a flown ``Track`` (as ``mavplan.flightlog`` reads any flight log: JSONL,
.tlog, .BIN, .ulg) and the plan it flew. Times are the vehicle's own clock in seconds, so a
sped-up simulator reports vehicle time.

Flight time is measured from *departure* (the last sample within ``STATION_RADIUS_M`` of the first
position before the vehicle leaves it) to *arrival* (the first later sample within
``STATION_RADIUS_M`` of the plan's end point once the track has been twice that far from it, so
that a round trip does not arrive as it leaves; for a plan with a turn radius, which a fixed wing
flies past its end point rather than stopping on it, the first closest pass of the track within
``PASS_RADIUS_M`` once it has been twice that far away, interpolated between samples); coverage,
speeds and entry times are taken over the track up to arrival, so a return-to-launch leg after the
mission does not count. Entry times are seconds after departure; a disk the vehicle sits in before
it departs counts as entered at 0.
A vehicle that never leaves its first position by more than ``STATION_RADIUS_M`` never departs
and has no flight time: ``flight_time_s`` and ``mean_ground_speed_m_s`` are null, ``departed``
false, and the summary says so with the log's length (``log_duration_s``).

A fixed wing flying a plan with a turn radius takes off behind q0 and climbs out through it
(``mission.build``): its *take-off* runs from departure to its first pass of q0 within
``PASS_RADIUS_M`` (interpolated between samples) and is reported apart (``takeoff_s``,
``takeoff_max_ground_speed_m_s``); flight time, speeds and length are then the *legs'*, from that
pass to arrival, the part of the flight the plan's T and V_max promise.

Wind: the plan's (``wind_planned``, still air when the scenario has none) against the autopilot's
estimate in the log (``wind_estimated``: the mean of its samples' estimates over the legs; null
when the log has none), the airspeed flown (``max_airspeed_m_s``, ``mean_airspeed_m_s``: ground
velocity − wind estimate, the samples' ``airspeed_m_s``), and the flight time against the time
the plan predicted in its wind (``predicted_flight_s``, ``Plan.duration_s``) and against what the
plan's own timing (``LegTimer``) makes of it in the estimated wind (``predicted_in_estimate_s``).
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mavplan import geometry
from mavplan.flightlog import Track
from mavplan.planning.result import Collected, Plan
from mavplan.wind import Wind

STATION_RADIUS_M = 3.0
"""Horizontal distance within which the vehicle counts as at its start or at the plan's end."""

PASS_RADIUS_M = 50.0
"""How close a fixed wing's track passing the end point counts as its arrival, metres: the real
ArduPlane plane-jet and PX4 plane passed 17-32 m from it at the end of turn-aware plans."""

SPEED_TOL_M_S = 0.5
"""Ground speed above V_max that still counts as within the cap (estimator and overshoot noise)."""
FIXED_WING_SPEED_RTOL = 0.05
"""The same for a plan with a turn radius, as a fraction of V_max when larger: a fixed wing holds
its airspeed by trading height for speed (TECS) and its airspeed parameters are rounded (the
real plane-jet's legs topped at 51.6 m/s, 3 % over, at V_max 50)."""


# --------------------------------------------------------------------------- coverage


class Coverage:
    """Incremental disk-entry tracking over ENU samples; used live by the logger and offline by
    ``analyse`` so that both judge a flight the same way.

    ``update`` returns the disks first entered on the segment from the previous sample, with the
    entry time interpolated along the segment, in seconds after departure.
    """

    def __init__(self, plan: Plan) -> None:
        sc = plan.scenario
        self.ids = sc.ids
        self.centers, self.radii = sc.centers, sc.radii
        self.end = sc.end
        self.passing = plan.poses is not None
        # an arrival counts once the track has been twice its radius (a pass: PASS_RADIUS_M;
        # else STATION_RADIUS_M) from the end: a round trip's departure is no arrival
        self._away = False
        self.entries: dict[str, float] = {}
        self.t_departure: float | None = None
        self.t_arrival: float | None = None
        self._origin: np.ndarray | None = None
        self._prev: tuple[float, np.ndarray] | None = None
        self._todo = np.arange(sc.n)

    @property
    def done(self) -> bool:
        """True once the vehicle has arrived at the plan's end: later samples are ignored."""
        return self.t_arrival is not None

    def update(self, t_s: float, x_m: float, y_m: float) -> list[tuple[str, float]]:
        """Feed one sample (vehicle time s, ENU m); returns the new entries (id, s after
        departure) in entry order."""
        if self.done:
            return []
        p = np.array([x_m, y_m], float)
        if self._origin is None:
            self._origin = p
        prev = self._prev or (t_s, p)
        self._prev = (t_s, p)
        if self.t_departure is None and np.linalg.norm(p - self._origin) > STATION_RADIUS_M:
            self.t_departure = prev[0]
        new: list[tuple[str, float]] = []
        if len(self._todo):
            seg = np.vstack([prev[1], p])
            hit, s = geometry.first_entries(seg, self.centers[self._todo], self.radii[self._todo])
            length = float(np.linalg.norm(p - prev[1]))
            for h, s_m in zip(hit.tolist(), s.tolist(), strict=True):
                t = prev[0] + (t_s - prev[0]) * (s_m / length if length > 0 else 1.0)
                sid = self.ids[int(self._todo[h])]
                self.entries[sid] = self.since_departure(t)
                new.append((sid, self.entries[sid]))
            if len(hit):
                self._todo = np.delete(self._todo, hit)
        if self.t_departure is None:
            return new
        far = 2 * (PASS_RADIUS_M if self.passing else STATION_RADIUS_M)
        self._away = self._away or np.linalg.norm(p - self.end) > far
        if not self.passing:
            if self._away and np.linalg.norm(p - self.end) <= STATION_RADIUS_M:
                self.t_arrival = t_s
            return new
        d, u = geometry.segment_distances(prev[1], p, self.end)
        # closest on this segment (u < 1), not still closing in
        if self._away and d[0] <= PASS_RADIUS_M and u[0] < 1.0:
            self.t_arrival = prev[0] + (t_s - prev[0]) * float(u[0])
        return new

    def since_departure(self, t_s: float) -> float:
        """Seconds after departure (0 before it)."""
        return 0.0 if self.t_departure is None else max(0.0, t_s - self.t_departure)


def track_enu(track: Track, plan: Plan) -> np.ndarray:
    """The track's horizontal positions in the plan's ENU frame, shape (M, 2), metres."""
    x, y = plan.scenario.frame().to_enu(track.lat_deg, track.lon_deg)
    return np.column_stack([x, y])


def mse_of(plan: Collected, ids: list[str]) -> float | None:
    """The MSE of eq. (2) of the plan's (or fleet's) scenario over the sensors ``ids``; None
    for none collected."""
    value = plan.scenario.mse(ids)
    return None if math.isinf(value) else value


def _wind_report(track: Track, plan: Plan, window: slice) -> dict[str, Any]:
    """The report's wind keys (see module doc) over the samples ``window`` of the legs."""
    sc = plan.scenario
    w = track.wind_m_s[window]
    w = w[np.isfinite(w[:, 0])]
    air = track.airspeed_m_s[window]
    air = air[np.isfinite(air)]
    estimated = Wind.from_velocity(*map(float, w.mean(axis=0))) if len(w) else None
    predicted = None
    if estimated is not None and estimated.speed_m_s < sc.uav.airspeed_max_m_s:
        timer = replace(sc, wind=estimated).leg_timer()
        predicted = round(timer.path_time(plan.waypoints_m), 3)
    return {
        "wind_planned": sc.wind.to_json(),
        "wind_estimated": None
        if estimated is None
        else {k: round(v, 3) for k, v in estimated.to_json().items()},
        "max_airspeed_m_s": round(float(air.max()), 3) if len(air) else None,
        "mean_airspeed_m_s": round(float(air.mean()), 3) if len(air) else None,
        "predicted_flight_s": round(plan.duration_s, 3),
        "predicted_in_estimate_s": predicted,
    }


def _speed_tol_m_s(plan: Plan) -> float:
    v = plan.scenario.uav.v_max_m_s
    return SPEED_TOL_M_S if plan.poses is None else max(SPEED_TOL_M_S, FIXED_WING_SPEED_RTOL * v)


def first_pass_s(t_s: np.ndarray, xy: np.ndarray, point: np.ndarray) -> float | None:
    """The time of the track's first closest pass of ``point`` within PASS_RADIUS_M (on the
    segment where it is closest, not still closing in), interpolated; None when it never
    passes that close."""
    d, u = geometry.point_segment_distances(xy, point)
    hits = np.flatnonzero((d <= PASS_RADIUS_M) & (u < 1.0))
    if not len(hits):
        return None
    i = int(hits[0])
    return float(t_s[i] + (t_s[i + 1] - t_s[i]) * u[i])


def analyse(track: Track, plan: Plan) -> dict[str, Any]:
    """The report.json document for ``track`` flown against ``plan`` (see module docstring)."""
    return analyse_departure(track, plan)[0]


def analyse_departure(track: Track, plan: Plan) -> tuple[dict[str, Any], float | None]:
    """``analyse``'s document and the vehicle time (s) of the departure (None: never)."""
    sc = plan.scenario
    xy = track_enu(track, plan)
    cov = Coverage(plan)
    last = len(track) - 1
    for i, (t, p) in enumerate(zip(track.t_s.tolist(), xy, strict=True)):
        cov.update(t, p[0], p[1])
        if cov.done:
            last = i
            break
    t_dep = cov.t_departure if cov.t_departure is not None else float(track.t_s[0])
    first = int(np.searchsorted(track.t_s, t_dep))
    t_legs = None
    behind = np.hypot(*(xy[first] - sc.start)) > PASS_RADIUS_M  # took off behind q0
    if plan.poses is not None and behind and last > first:
        t_legs = first_pass_s(track.t_s[first : last + 1], xy[first : last + 1], sc.start)
    legs = first if t_legs is None else int(np.searchsorted(track.t_s, t_legs, side="right"))
    window = slice(legs, last + 1)
    flown = sorted(cov.entries, key=lambda sid: (cov.entries[sid], sc.ids.index(sid)))
    planned = list(plan.visited)
    missed = [sid for sid in planned if sid not in cov.entries]
    index = {sid: i for i, sid in enumerate(sc.ids)}
    miss_idx = [index[sid] for sid in missed]
    gaps = (
        geometry.polyline_distances(xy[: last + 1], sc.centers[miss_idx]) - sc.radii[miss_idx]
        if miss_idx
        else []
    )
    departed = cov.t_departure is not None
    flight_time = float(track.t_s[last] - (t_dep if t_legs is None else t_legs))
    speeds = track.ground_speed_m_s[window]
    climb = track.ground_speed_m_s[first:legs]
    max_speed = float(speeds.max()) if len(speeds) else 0.0
    flown_len = geometry.path_length(xy[window])
    dt = np.diff(track.t_s)
    v_max, budget = sc.uav.v_max_m_s, sc.uav.flight_time_s
    weight = dict(zip(sc.ids, sc.weights.tolist(), strict=True))
    doc = {
        "source": track.source,
        "format": track.format,
        "samples": len(track),
        "sample_rate_hz": round(1.0 / float(np.median(dt)), 3) if len(dt) else None,
        "scenario": sc.name,
        "method": plan.method,
        "n": sc.n,
        "k_planned": plan.k,
        "k_flown": len(flown),
        "weight_planned": round(plan.weight, 9),
        "weight_flown": round(sum(weight[sid] for sid in flown), 9),
        "planned": planned,
        "flown": flown,
        "missed": missed,
        "missed_by_m": {sid: round(float(g), 3) for sid, g in zip(missed, gaps, strict=True)},
        "extra": [sid for sid in flown if sid not in set(planned)],
        "entries": {sid: round(cov.entries[sid], 3) for sid in flown},
        "mse_planned": mse_of(plan, planned),
        "mse": mse_of(plan, flown),
        "max_ground_speed_m_s": round(max_speed, 3),
        "mean_ground_speed_m_s": (
            round(flown_len / flight_time, 3) if departed and flight_time > 0 else None
        ),
        "v_max_m_s": v_max,
        "speed_within_v_max": max_speed <= v_max + _speed_tol_m_s(plan),
        "flight_time_s": round(flight_time, 3) if departed else None,
        "flight_time_budget_s": budget,
        "takeoff_s": None if t_legs is None else round(t_legs - t_dep, 3),
        "takeoff_max_ground_speed_m_s": round(float(climb.max()), 3) if len(climb) else None,
        "within_budget": cov.done and flight_time <= budget,
        "departed": departed,
        "reached_end": cov.done,
        "planned_length_m": round(plan.length_m, 3),
        "flown_length_m": round(flown_len, 3),
        "max_rel_alt_m": round(float(track.rel_alt_m.max()), 3),
        "log_duration_s": round(float(track.t_s[-1] - track.t_s[0]), 3),
        **_wind_report(track, plan, window),
        "warnings": list(track.warnings),
    }
    return doc, cov.t_departure


# --------------------------------------------------------------------------- writing


def _takeoff_note(r: dict[str, Any]) -> str:
    if r.get("takeoff_s") is None:
        return ""
    return (
        f", q0 to qF (take-off {r['takeoff_s']:.1f} s before, at most "
        f"{r['takeoff_max_ground_speed_m_s']:.2f} m/s)"
    )


def _never_departed(r: dict[str, Any]) -> str:
    return (
        f"never departed: the vehicle stayed within {STATION_RADIUS_M:g} m of where the "
        f"{r['log_duration_s']:.1f} s log starts (T = {r['flight_time_budget_s']:g} s)"
    )


def _mean_speed(r: dict[str, Any]) -> str:
    v = r["mean_ground_speed_m_s"]
    return "-" if v is None else f"{v:.2f}"


def describe_wind(w: Wind) -> str:
    """``w`` as "5.3 m/s from 46°" (the estimate's own precision is no more)."""
    return Wind(round(w.speed_m_s, 1), round(w.from_deg) % 360).describe()


def wind_summary(r: dict[str, Any]) -> str | None:
    """Planned against estimated wind; None when the plan is for still air and the log holds no
    estimate (a flight of before the wind)."""
    planned, est = Wind(**r["wind_planned"]), r["wind_estimated"]
    if planned.calm and est is None:
        return None
    said = "none in the log" if est is None else f"{describe_wind(Wind(**est))} (the autopilot's)"
    return f"planned {planned.describe()}, estimated {said}"


def _airspeed_line(r: dict[str, Any]) -> str | None:
    if r["max_airspeed_m_s"] is None:
        return None
    return (
        f"max {r['max_airspeed_m_s']:.2f} m/s, mean {r['mean_airspeed_m_s']:.2f} m/s "
        "(ground velocity − wind estimate)"
    )


def _predicted(r: dict[str, Any]) -> str:
    """The flight time against the plan's prediction (and in the estimated wind)."""
    t, p, q = r["flight_time_s"], r["predicted_flight_s"], r["predicted_in_estimate_s"]
    text = f"; predicted {p:.1f} s ({t / p - 1:+.0%})" if p > 0 else ""
    return text + ("" if q is None else f", {q:.1f} s in the estimated wind")


def summary(report: dict[str, Any]) -> str:
    """A few lines for the terminal."""
    r = report
    lines = [
        f"flown      K = {r['k_flown']} of {r['k_planned']} planned ({r['n']} sensors), "
        f"weight {r['weight_flown']:g} of {r['weight_planned']:g}",
        f"missed     {', '.join(f'{s} by {d:.1f} m' for s, d in r['missed_by_m'].items())}"
        if r["missed"]
        else "missed     none",
        f"speed      max {r['max_ground_speed_m_s']:.2f} m/s, mean {_mean_speed(r)} m/s, "
        f"V_max {r['v_max_m_s']:g} m/s",
        "time       "
        + (
            f"{r['flight_time_s']:.1f} s of T = {r['flight_time_budget_s']:g} s"
            + ("" if r["reached_end"] else " (never reached the end point)")
            + _takeoff_note(r)
            + _predicted(r)
            if r["departed"]
            else _never_departed(r)
        ),
        "MSE        " + ("inf" if r["mse"] is None else f"{r['mse']:.6g}"),
    ]
    wind, air = wind_summary(r), _airspeed_line(r)
    if air:
        lines.insert(3, f"airspeed   {air}")
    if wind:
        lines.insert(3, f"wind       {wind}")
    if r["extra"]:
        lines.insert(2, f"extra      {', '.join(r['extra'])} (entered, not planned)")
    lines += [f"warning    {w}" for w in r["warnings"]]
    return "\n".join(lines)


def _html(report: dict[str, Any], png: bytes) -> str:
    r = report
    rows = [
        ("scenario", f"{r['scenario']} ({r['method']})"),
        ("SNs collected", f"{r['k_flown']} flown / {r['k_planned']} planned of {r['n']}"),
        ("weight collected", f"{r['weight_flown']:g} flown / {r['weight_planned']:g} planned"),
        ("missed", ", ".join(f"{s} ({d:.1f} m)" for s, d in r["missed_by_m"].items()) or "none"),
        ("extra", ", ".join(r["extra"]) or "none"),
        ("MSE", "inf" if r["mse"] is None else f"{r['mse']:.6g}"),
        (
            "max / mean ground speed",
            f"{r['max_ground_speed_m_s']:.2f} / "
            f"{_mean_speed(r)} m/s (V_max {r['v_max_m_s']:g} m/s)",
        ),
        *((("wind", w),) if (w := wind_summary(r)) else ()),
        *((("airspeed", a),) if (a := _airspeed_line(r)) else ()),
        (
            "flight time",
            f"{r['flight_time_s']:.1f} s (T = {r['flight_time_budget_s']:g} s)"
            + _takeoff_note(r)
            + _predicted(r)
            if r["departed"]
            else _never_departed(r),
        ),
        (
            "path length",
            f"{r['flown_length_m']:.0f} m flown, {r['planned_length_m']:.0f} m planned",
        ),
        ("log", f"{r['source']} ({r['format']}, {r['samples']} samples)"),
        *(("warning", w) for w in r["warnings"]),
    ]
    entries = "\n".join(
        f"<tr><td>{html.escape(s)}</td><td>{t:.1f}</td></tr>" for s, t in r["entries"].items()
    )
    return html_page(
        f"Flight report: {r['scenario']}",
        "planned and flown paths over the sensor disks",
        png,
        f"<table>\n{html_rows(rows)}\n</table>\n<h2>Entry times (s after departure)</h2>\n"
        f"<table><tr><th>SN</th><th>t / s</th></tr>\n{entries}\n</table>\n",
    )


def html_rows(rows: list[tuple[str, str]]) -> str:
    """Table rows of (heading, text) pairs, escaped."""
    return "\n".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows
    )


def html_page(heading: str, alt: str, png: bytes, body: str) -> str:
    """A self-contained report page: ``heading`` (also the title, after "mavplan"), the figure
    ``png`` described by ``alt``, then the HTML ``body``."""
    img = base64.b64encode(png).decode("ascii")
    title = html.escape(heading[0].lower() + heading[1:])
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>mavplan {title}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:1em auto}}
table{{border-collapse:collapse}}th,td{{border:1px solid #ccc;padding:.2em .6em;text-align:left}}
img{{max-width:100%}}</style></head><body>
<h1>{html.escape(heading)}</h1>
<img alt="{html.escape(alt)}" src="data:image/png;base64,{img}">
{body}</body></html>
"""


def write_report(track: Track, plan: Plan, out_dir: str | Path) -> dict[str, Any]:
    """Analyse and write ``report.json``, ``report.png`` and a self-contained ``report.html``
    into ``out_dir`` (each atomically); returns the report document."""
    from mavplan import plots
    from mavplan.ioutil import write_json_atomic, write_text_atomic

    out = Path(out_dir)
    report = analyse(track, plan)
    write_json_atomic(out / "report.json", report)
    png = plots.save_report_figure(plan, track_enu(track, plan), report, out / "report.png")
    write_text_atomic(out / "report.html", _html(report, png.read_bytes()))
    return report
