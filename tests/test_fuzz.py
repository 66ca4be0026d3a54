"""Mangled input through the real commands: every file is refused with a one-line error (exit 2)
or accepted, never a traceback, and a refused run leaves no output behind.

A seeded mutator of our own (deterministic: the same seed gives the same files): byte-level
damage (bit flips, cut, spliced or non-UTF-8 bytes) and structure-aware damage (a value of a
parsed document, a field of a line or a whole line replaced by an awkward one).
"""

from __future__ import annotations

import json
import math
import random
import struct
from pathlib import Path

import numpy as np
import pytest
import yaml

from mavplan.cli import main
from mavplan.sim import free_udp_port

AWKWARD = [
    0,
    -1,
    -0.0,
    1e-300,
    1e300,
    -1e300,
    2**64,
    math.nan,
    math.inf,
    True,
    None,
    "",
    "x",
    "1e999",
    "\u00e9\u2603",
    [],
    {},
    [1, 2, 3],
    {"a": 1},
]
AWKWARD_WORDS = ["", "nan", "inf", "-inf", "-1", "0", "1e400", "x", "99999999999999999999", "1,5"]

SCENARIO = """\
name: fuzz
origin: {lat_deg: -35.363261, lon_deg: 149.16523, alt_m: 584}
area_m: [-600, -600, 600, 600]
uav: {start_m: [-500, -500], end_m: [500, 500], v_max_m_s: 10, flight_time_s: 300,
  altitude_m: 50}
defaults: {radius_m: 80}
sensors:
  - {id: "1", x_m: -200, y_m: 100}
  - {id: "2", x_m: 300, y_m: -250, radius_m: 120}
  - {id: "3", x_m: 0, y_m: 400, weight: 2}
  - {id: "4", x_m: 250, y_m: 250, noise_var: 0.5}
estimation: {noise_var: 1.0, signal_range: 1.0, bits: 10}
"""


# --------------------------------------------------------------------------- the mutator
def mangle_bytes(rng: random.Random, data: bytes) -> bytes:
    """``data`` damaged at byte level in one of six ways."""
    b = bytearray(data)
    i = rng.randrange(len(b) + 1)
    j = min(len(b), i + rng.randrange(1, 64))
    kind = rng.randrange(6)
    if kind == 0 and b:
        b[min(i, len(b) - 1)] ^= 1 << rng.randrange(8)
    elif kind == 1:
        del b[i:j]
    elif kind == 2:
        b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 8)))
    elif kind == 3:
        b[i:i] = rng.choice([b"\xff\xfe", b"\x80", b"\xc3(", b"\x00", b"\xed\xa0\x80"])
    elif kind == 4:
        b[i:i] = b[i:j]  # a repeated stretch
    else:
        del b[i:]  # cut short
    return bytes(b)


def mangle_document(rng: random.Random, doc):
    """A copy of the parsed JSON/YAML ``doc`` with one node replaced, dropped or repeated."""
    doc = json.loads(json.dumps(doc))
    parent, key = None, None
    node = doc
    while isinstance(node, dict | list) and node and rng.random() < 0.8:
        parent = node
        key = rng.choice(list(node)) if isinstance(node, dict) else rng.randrange(len(node))
        node = node[key]
    if parent is None:
        return rng.choice(AWKWARD)
    kind = rng.randrange(4)
    if kind == 0:
        del parent[key]
    elif kind == 1 and isinstance(parent, list):
        parent.insert(key, parent[key])  # a repeated element: a duplicate id, say
    else:
        parent[key] = rng.choice(AWKWARD)
    return doc


def mangle_lines(rng: random.Random, text: str, sep: str | None) -> str:
    """``text`` with one line dropped or repeated, or one of its ``sep``-separated fields (or
    JSON values, for ``sep`` None) replaced by an awkward word."""
    lines = text.splitlines()
    n = rng.randrange(len(lines))
    kind = rng.randrange(3)
    if kind == 0:
        del lines[n]
    elif kind == 1:
        lines.insert(n, lines[rng.randrange(len(lines))])
    elif sep is None:
        lines[n] = json.dumps(mangle_document(rng, json.loads(lines[n])))
    else:
        fields = lines[n].split(sep)
        fields[rng.randrange(len(fields))] = rng.choice(AWKWARD_WORDS)
        lines[n] = sep.join(fields)
    return "\n".join(lines) + "\n"


def mutant(rng: random.Random, path: Path) -> bytes:
    """A mangled copy of the file ``path``: byte-level or structure-aware, half and half (a
    binary .tlog only byte-level)."""
    data = path.read_bytes()
    if rng.random() < 0.5 or path.suffix == ".tlog":
        return mangle_bytes(rng, data)
    text = data.decode()
    if path.suffix in (".yaml", ".json", ".plan"):
        doc = yaml.safe_load(text) if path.suffix == ".yaml" else json.loads(text)
        return json.dumps(mangle_document(rng, doc)).encode()  # JSON is YAML too
    return mangle_lines(rng, text, "\t" if path.suffix == ".waypoints" else None).encode()


# --------------------------------------------------------------------------- inputs
@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    """A scenario, the plan and missions written from it, and a flight along the plan logged as
    our JSONL and as a MAVLink .tlog."""
    from pymavlink.dialects.v20 import common

    from mavplan import flightlog
    from mavplan.planning import load_plan

    d = tmp_path_factory.mktemp("good")
    (d / "scenario.yaml").write_text(SCENARIO)
    assert main(["plan", str(d / "scenario.yaml"), "--method", "strip", "-o", str(d)]) == 0
    plan = load_plan(d / "plan.json")
    p = plan.waypoints_m
    s = np.linspace(0.0, 1.0, 40)
    xy = np.vstack([p[i] + np.outer(s, p[i + 1] - p[i]) for i in range(len(p) - 1)])
    lat, lon = plan.scenario.frame().to_geodetic(xy[:, 0], xy[:, 1])
    samples = [
        flightlog.FlightSample(float(t), float(a), float(b), 50.0, 10.0, 1).to_json()
        for t, (a, b) in enumerate(zip(lat, lon, strict=True))
    ]
    (d / "flight.jsonl").write_text("\n".join(samples) + "\n")
    mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
    with (d / "flight.tlog").open("wb") as fh:
        for t, (a, b) in enumerate(zip(lat, lon, strict=True)):
            msg = common.MAVLink_global_position_int_message(
                t * 1000, round(a * 1e7), round(b * 1e7), 634000, 50000, 1000, 0, 0, 0
            )
            fh.write(struct.pack(">Q", t * 1_000_000) + msg.pack(mav))
    assert (
        main(["report", str(d / "flight.tlog"), "--plan", str(d / "plan.json"), "-o", str(d / "r")])
        == 0
    )
    return d


def run(argv: list[str], out: Path, capsys) -> int:
    """``mavplan argv``: exit 0, or 2 with one line naming the problem and ``out`` not written;
    ``1`` for an upload that found no vehicle."""
    code = main(argv)
    err = capsys.readouterr().err
    if code != 0:
        assert err.startswith("mavplan: error: ") and err.count("\n") == 1, err
        assert code == 2 or (argv[0] == "upload" and "heartbeat" in err), err
        assert not out.exists() or not any(out.iterdir() if out.is_dir() else [out]), argv
    return code


def cases(seed: int, n: int, path: Path, dest: Path):
    rng = random.Random(seed)
    for k in range(n):
        case = dest / f"case{k}"
        case.mkdir(parents=True)
        target = case / path.name
        target.write_bytes(mutant(rng, path))
        yield target, case / "out"


def test_plan_on_mangled_scenarios(good, tmp_path, capsys):
    codes = set()
    for target, out in cases(1, 40, good / "scenario.yaml", tmp_path):
        method = ["--method", "strip"] if target.stat().st_size % 2 else []
        codes.add(run(["plan", str(target), *method, "-o", str(out)], out, capsys))
    assert codes == {0, 2}  # some mutants get past the parser into the planners


def test_export_of_mangled_plans(good, tmp_path, capsys):
    codes = set()
    for target, out in cases(2, 40, good / "plan.json", tmp_path):
        argv = ["export", str(target), "--format", "plan", "-o", str(out / "m.plan")]
        codes.add(run(argv, out, capsys))
    assert codes == {0, 2}


@pytest.mark.parametrize("log", ["flight.jsonl", "flight.tlog"])
def test_report_of_mangled_flight_logs(good, tmp_path, capsys, log):
    # its plan.json is read as export reads it, fuzzed above
    codes = set()
    for target, out in cases(3, 10, good / log, tmp_path):
        argv = ["report", str(target), "--plan", str(good / "plan.json"), "-o", str(out)]
        codes.add(run(argv, out, capsys))
    # a damaged .tlog packet is dropped by pymavlink's robust parser, the rest is read
    assert codes == ({0} if log == "flight.tlog" else {0, 2})


@pytest.mark.parametrize("name", ["mission.plan", "mission.waypoints"])
def test_upload_of_mangled_missions(good, tmp_path, capsys, name):
    url = f"udpin://127.0.0.1:{free_udp_port()}"
    codes = set()
    for target, out in cases(5, 30, good / name, tmp_path):
        codes.add(run(["upload", str(target), "--connect", url, "--timeout", "0.1"], out, capsys))
    assert codes == {1, 2}  # refused at once, or read and then no vehicle answered
