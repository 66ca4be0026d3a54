"""What ``fly`` and ``report`` do with a fleet plan: the ``--connect`` forms of a fleet (ID=URL,
a YAML file of them), flying every vehicle or sortie, and the fleet report of its logs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from mavplan.cli.common import DEFAULT_CONNECT
from mavplan.errors import InputError

if TYPE_CHECKING:
    from mavplan.planning import FleetPlan


def connections(given: list[str] | None) -> dict[str, str] | str | None:
    """The ``--connect`` options as one URL, or a mapping id -> URL (``ID=URL`` options, or a
    YAML file of them); None when none is given. InputError for a malformed one, an id given
    twice, or a URL beside ID=URLs."""
    if not given:
        return None
    urls, named = [], {}
    for item in given:
        before, eq, url = item.partition("=")
        if eq and "://" not in before:
            if not before or not url:
                raise InputError(
                    f"--connect {item!r}: expected ID=URL, e.g. a=udpin://0.0.0.0:14541"
                )
            pairs = {before: url}
        elif item.lower().endswith((".yaml", ".yml")):
            pairs = _connection_file(item)
        else:
            urls.append(item)
            continue
        for vid, url in pairs.items():
            if vid in named:
                raise InputError(f"--connect: vehicle {vid!r} is given twice")
            named[vid] = url
    if (urls and named) or len(urls) > 1:
        raise InputError(
            f"--connect {' '.join(given)}: give one URL (one vehicle, or sorties) or ID=URL "
            "for each vehicle of a fleet, not both"
        )
    return urls[0] if urls else named


def _connection_file(path: str) -> dict[str, str]:
    """The mapping vehicle id -> MAVLink URL of the YAML file ``path``."""
    import yaml

    from mavplan.ioutil import read_text

    if not Path(path).is_file():
        raise InputError(f"--connect {path}: the file does not exist")
    try:
        doc = yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise InputError(f"--connect {path}: not valid YAML: {exc}") from None
    if not (
        isinstance(doc, dict)
        and doc
        and all(isinstance(k, str | int) and isinstance(v, str) for k, v in doc.items())
    ):
        raise InputError(
            f"--connect {path}: expected a mapping of vehicle ids to MAVLink URLs, "
            "e.g. 'a: udpin://0.0.0.0:14541'"
        )
    return {str(k): v for k, v in doc.items()}


def fly_fleet_plan(
    args: argparse.Namespace, fleet: FleetPlan, connect: dict[str, str] | str | None
) -> int:
    """'fly' of a fleet plan: every vehicle's mission beside the plan, <folder>/<id>/mission.plan,
    on its own connection (sorties: one after another on one), each logged to <-o>/<id>.jsonl."""
    from mavplan import flightlog, report, vehicle

    folder = Path(args.plan).parent
    if args.mission is not None:
        raise InputError(
            f"{args.mission}: a fleet plan flies each vehicle's own mission, "
            f"{folder / '<id>' / 'mission.plan'}: give no mission file"
        )
    out = Path(args.output) if args.output else folder
    if out.suffix.lower() == ".jsonl":
        raise InputError(f"-o {out}: a fleet writes one log per vehicle, DIR/<id>.jsonl: give DIR")
    sources = {vid: vehicle.mission_file(folder / vid / "mission.plan") for vid in fleet.ids}
    sorties = bool(fleet.scenario.sorties)
    result = vehicle.fly_fleet(
        sources,
        fleet,
        connect or DEFAULT_CONNECT,
        out,
        timeout_s=args.timeout,
        rate_hz=args.rate,
        next_sortie=_battery_swap if sorties else None,
    )
    for vid, flight in result.flights.items():
        log = flight.log
        if flight.end == "interrupted":
            print(f"stopped    {vid} by Ctrl-C; its log keeps {log.samples} samples: {log.path}")
        elif flight.end == "failed":
            print(f"failed     {vid}: {flight.error}; {log.samples} samples logged to {log.path}")
        else:
            print(
                f"flight     {vid} {flight.end}; {len(log.entries)} SNs entered, {log.samples} "
                f"samples logged to {log.path}"
            )
    left = [vid for vid in fleet.ids if vid not in result.flights]
    if result.stopped:
        print(f"stopped    before {', '.join(left)}: not flown")
    what = "sorties" if sorties else "vehicles"
    print(
        f"fleet      {len(result.entered)} SNs entered of the {fleet.k} planned, by "
        f"{len(result.flights)} of {len(fleet.ids)} {what}"
    )
    ends = {f.end for f in result.flights.values()}
    if "interrupted" in ends:
        return 130
    if args.report:
        for vid, route in zip(fleet.ids, fleet.routes, strict=True):
            if vid in result.flights and result.flights[vid].end != "failed":
                where = Path(args.report) / vid
                track = flightlog.read_flight(result.flights[vid].log.path)
                print(f"report     {vid}")
                print(report.summary(report.write_report(track, route, where)))
                print(f"wrote      {where / 'report.json'}, report.png, report.html")
    return 1 if "failed" in ends else 0


def _battery_swap(flown: str, result, following: str) -> bool:
    """Between sorties: say that ``flown`` has ended and wait for Enter (True) or the end of
    the input (False: no more sorties)."""
    print(
        f"sortie     {flown} {result.end}; change the battery, then press Enter to fly "
        f"{following} (Ctrl-D stops)",
        flush=True,
    )
    try:
        input()
    except EOFError:
        return False
    return True


def report_fleet(fleet: FleetPlan, listed: list[str], named: list[str], out: Path) -> None:
    """'report' of a fleet plan: one report of all its routes into ``out``, each route's log
    given by ``fleet_logs``; prints its summary."""
    from mavplan import fleetreport, flightlog

    logs = fleet_logs(fleet.ids, listed, named)
    tracks = {vid: flightlog.read_flight(path) for vid, path in logs.items()}
    print(fleetreport.fleet_summary(fleetreport.write_fleet_report(tracks, fleet, out)))


def fleet_logs(ids: tuple[str, ...], listed: list[str], named: list[str]) -> dict[str, str]:
    """Each route's log (route id → path) from ``listed`` (one per route, in the fleet's order)
    or ``named`` (``ID=PATH``; a route left out is not flown), not both. InputError for an
    unknown id, a route or a log given twice, or a list of the wrong length."""
    order = ", ".join(ids)
    if listed and named:
        raise InputError("give the logs in the fleet's order or as --flight ID=PATH, not both")
    if listed:
        named_here = next(
            (p for p in listed if p.partition("=")[0] in ids and not Path(p).exists()), None
        )
        if named_here:
            raise InputError(
                f"{named_here}: a log tied to a route is given as --flight {named_here}"
            )
        if len(listed) != len(ids):
            raise InputError(
                f"the fleet's {len(ids)} routes ({order}) take {len(ids)} logs in that order, got "
                f"{len(listed)}; name each with --flight ID=PATH to leave a route out"
            )
        pairs = list(zip(ids, listed, strict=True))
    elif named:
        pairs = []
        for text in named:
            vid, eq, path = text.partition("=")
            if not (eq and vid and path):
                raise InputError(f"--flight {text!r}: expected ID=PATH, one of the routes {order}")
            if vid not in ids:
                raise InputError(f"--flight {text!r}: no route {vid!r} in the fleet ({order})")
            pairs.append((vid, path))
    else:
        raise InputError(
            f"give each route's log: --flight ID=PATH (repeated) or one log per route in the "
            f"fleet's order ({order})"
        )
    logs: dict[str, str] = {}
    for vid, path in pairs:
        if vid in logs:
            raise InputError(f"route {vid!r} is given two logs: {logs[vid]} and {path}")
        twice = next(
            (v for v, p in logs.items() if Path(p).resolve() == Path(path).resolve()), None
        )
        if twice is not None:
            raise InputError(f"{path} is given as the log of routes {twice!r} and {vid!r}")
        logs[vid] = path
    return logs
