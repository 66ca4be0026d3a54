"""Sensor files in latitude/longitude (CSV, GeoJSON) and the origin they are placed through; what
a sensor's ``weight`` and ``noise_var`` mean for the objective and the reported MSE."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from mavplan.errors import InputError
from mavplan.geodesy import LocalFrame, Origin
from mavplan.planning import plan
from mavplan.scenario import from_dict, load, random_scenario

PAPER = Path(__file__).resolve().parents[1] / "missions" / "paper-n40.yaml"
BERLIN = {"lat_deg": 52.52, "lon_deg": 13.405, "alt_m": 34.0}


def _scenario_file(tmp_path: Path, sensors, origin: dict | None = BERLIN, name="s.yaml") -> Path:
    doc = {
        "name": "files",
        "uav": {
            "start_m": [-2000, -2000],
            "end_m": [2000, 2000],
            "v_max_m_s": 50,
            "flight_time_s": 300,
        },
        "defaults": {"radius_m": 200},
        "sensors": sensors,
    }
    if origin is not None:
        doc["origin"] = origin
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def _plan_json(sc) -> dict:
    """plan.json without what depends on the clock."""
    doc = plan(sc).to_dict()
    doc.pop("runtime_s")
    doc["stats"] = {k: v for k, v in doc["stats"].items() if not k.endswith("_s")}
    return doc


def test_csv_in_lat_lon_is_planned_exactly_as_the_same_sensors_in_metres(tmp_path):
    ref = random_scenario(40, 4000, 11)
    frame = LocalFrame(Origin(**BERLIN))
    lat, lon = frame.to_geodetic(ref.centers[:, 0], ref.centers[:, 1])
    extra = [(75.0 + i, 1.0 + i % 3, 0.5 + i % 2) for i in range(ref.n)]  # radius, weight, σ²
    metres = ["id,x_m,y_m,radius_m,weight,noise_var"]
    degrees = ["id,lat_deg,lon_deg,radius_m,weight,noise_var"]
    for s, la, lo, (r, w, v) in zip(ref.sensors, lat, lon, extra, strict=True):
        metres.append(f"{s.id},{s.x_m!r},{s.y_m!r},{r},{w},{v}")
        degrees.append(f"{s.id},{float(la)!r},{float(lo)!r},{r},{w},{v}")
    (tmp_path / "m.csv").write_text("\n".join(metres) + "\n")
    (tmp_path / "d.csv").write_text("\n".join(degrees) + "\n")
    a = load(_scenario_file(tmp_path, "m.csv", name="m.yaml"))
    b = load(_scenario_file(tmp_path, "d.csv", name="d.yaml"))
    # the projection's round trip alone is off by nanometres; rounding to the micrometre undoes it
    x, y = frame.to_enu(lat, lon)
    assert np.abs(np.column_stack([x, y]) - ref.centers).max() < 1e-7
    assert np.array_equal(b.centers, ref.centers) and b.sensors == a.sensors
    pa, pb = _plan_json(a), _plan_json(b)
    assert pa["k"] > 0 and pa == pb


def test_lat_lon_sensors_without_an_origin_are_refused(tmp_path):
    (tmp_path / "d.csv").write_text("id,lat_deg,lon_deg\na,52.52,13.40\n")
    with pytest.raises(InputError, match=r"^d\.csv: sensors in latitude/longitude need the scen"):
        load(_scenario_file(tmp_path, "d.csv", origin=None))
    # the issue's case: Berlin points and no origin were planned about Zurich, K = 0, exit 0
    feats = [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [13.40, 52.52]},
         "properties": {"id": "a"}}
    ]  # fmt: skip
    (tmp_path / "b.geojson").write_text(
        json.dumps({"type": "FeatureCollection", "features": feats})
    )
    with pytest.raises(InputError, match=r"b\.geojson: .*origin: \{lat_deg, lon_deg, alt_m\}"):
        load(_scenario_file(tmp_path, "b.geojson", origin=None))
    # an origin without its altitude is no whole origin: 488 m is Zurich's, not Berlin's
    no_alt = {k: BERLIN[k] for k in ("lat_deg", "lon_deg")}
    with pytest.raises(InputError, match=r"whole origin"):
        load(_scenario_file(tmp_path, "b.geojson", origin=no_alt))
    sc = load(_scenario_file(tmp_path, "b.geojson"))
    assert np.abs(sc.centers).max() < 1000  # placed about Berlin


def test_half_an_origin_is_refused_and_sensors_in_metres_keep_the_default(tmp_path):
    doc = yaml.safe_load(PAPER.read_text())
    half = copy.deepcopy(doc)
    half["origin"] = {"lat_deg": 52.52}
    with pytest.raises(InputError, match=r"^origin: missing key 'lon_deg'$"):
        from_dict(half)
    # metres and no origin: as before, the default origin (PX4 SITL's home), the same plan
    del doc["origin"]
    sc = from_dict(doc)
    assert sc.origin == Origin() and _plan_json(sc) == _plan_json(load(PAPER))
    (tmp_path / "m.csv").write_text("id,x_m,y_m\na,10,20\n")
    assert load(_scenario_file(tmp_path, "m.csv", origin=None)).origin == Origin()


BAD_CSV = [
    (
        "neither pair",
        "id,x_m,lon_deg\na,1,2\n",
        r"needs columns id and either x_m,y_m .* or lat_deg",
    ),
    ("both pairs", "id,x_m,y_m,lat_deg,lon_deg\na,1,2,3,4\n", r"has both x_m,y_m and lat_deg,lon"),
    ("no id", "name,x_m,y_m\na,1,2\n", r"needs columns id .*; its header is 'name,x_m,y_m'"),
    ("unknown", "id,x_m,y_m,r\na,1,2,3\n", r"unknown column 'r' .*radius_m,weight,noise_var\)$"),
    ("latitude", "id,lat_deg,lon_deg\na,52.5,13.4\nb,95,13.4\n", r"line 3: lat_deg .*got 95\.0"),
    ("longitude", "id,lat_deg,lon_deg\na,52.5,181\n", r"line 2: lon_deg .*±180°, got 181\.0"),
    ("nan", "id,lat_deg,lon_deg\na,nan,13.4\n", r"line 2: lat_deg .*got nan"),
    ("empty", "id,lat_deg,lon_deg\na,,13.4\n", r"d\.csv line 2: no lat_deg$"),
    ("text", "id,lat_deg,lon_deg\na,52N,13.4\n", r"line 2: lat_deg is not a number: '52N'"),
]


@pytest.mark.parametrize(("label", "text", "message"), BAD_CSV, ids=[b[0] for b in BAD_CSV])
def test_a_bad_csv_is_refused_in_one_line(tmp_path, label, text, message):
    (tmp_path / "d.csv").write_text(text)
    with pytest.raises(InputError, match=message) as err:
        load(_scenario_file(tmp_path, "d.csv"))
    assert "\n" not in str(err.value)


def test_spaces_around_csv_headers_and_cells_are_ignored(tmp_path):
    (tmp_path / "d.csv").write_text("id, lat_deg , lon_deg\na, 52.52 ,13.405\n")
    sc = load(_scenario_file(tmp_path, "d.csv"))
    assert sc.centers.tolist() == [[0.0, 0.0]]


# --------------------------------------------------------------------------- weight and MSE

DELTA2 = 1 / (3 * 1023**2)  # the README's δ² = W²/(3(2^S − 1)²) for W = 1, S = 10: 3.18531e-7


def _doc(sensors: list[dict], noise_var: float = 1.0) -> dict:
    return {
        "uav": {"start_m": [0, 0], "end_m": [0, 0], "v_max_m_s": 10, "flight_time_s": 100},
        "defaults": {"radius_m": 50},
        "sensors": sensors,
        "estimation": {"noise_var": noise_var, "signal_range": 1.0, "bits": 10},
    }


ISSUE = [
    {"id": "a", "x_m": 100, "y_m": 0},
    {"id": "b", "x_m": 0, "y_m": 100, "weight": 2.5},
    {"id": "c", "x_m": -100, "y_m": 0, "noise_var": 4.0},
]


def test_a_weight_is_priority_only_and_the_mse_is_eq_2():
    p = plan(from_dict(_doc(ISSUE)))
    assert p.k == 3
    # eq. (2) over σ² = 1, 1 (the scenario's) and 4: (2/(1 + δ²) + 1/(4 + δ²))⁻¹ ≈ 4/9; the
    # weight 2.5 taken as a precision gave (1 + 2.5 + 0.25)⁻¹ = 0.2667
    assert p.mse == pytest.approx(1 / (2 / (1 + DELTA2) + 1 / (4 + DELTA2)), rel=1e-12)
    assert p.mse == pytest.approx(4 / 9, abs=1e-6)
    # c's objective weight is its precision relative to a sensor of the scenario's noise
    assert p.weight == pytest.approx(1 + 2.5 + (1 + DELTA2) / (4 + DELTA2), rel=1e-12)
    # no weights at all: the same MSE
    plain = [{k: v for k, v in s.items() if k != "weight"} for s in ISSUE]
    assert plan(from_dict(_doc(plain))).mse == p.mse


def test_homogeneous_mse_is_eq_2_as_printed_whatever_the_weights():
    sensors = [{**s, "weight": 3.0} for s in ISSUE[:2]]
    p = plan(from_dict(_doc(sensors, noise_var=0.04)))
    assert p.k == 2 and p.weight == 6.0
    assert p.mse == (0.04 + DELTA2) / 2


def test_own_noise_weighs_relative_to_the_scenarios_noise():
    # σ² = 0.04 in the scenario, 0.01 for c: c is worth 4 of the others, not 1/(0.01 + δ²) ≈ 100
    sensors = [ISSUE[0], {**ISSUE[2], "noise_var": 0.01}]
    sc = from_dict(_doc(sensors, noise_var=0.04))
    assert sc.weights.tolist() == pytest.approx([1.0, 4.0], rel=1e-4)
    assert sc.noise_vars.tolist() == [0.04, 0.01]
    assert sc.mse(["a", "c"]) == pytest.approx(1 / (1 / (0.04 + DELTA2) + 1 / (0.01 + DELTA2)))


def test_noise_var_must_be_finite():
    with pytest.raises(InputError, match=r"sensors\[0\] \(id 'a'\)\.noise_var must be a finite"):
        from_dict(_doc([{**ISSUE[0], "noise_var": float("inf")}]))


def test_the_readmes_csv_example_loads(tmp_path):
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    text = readme.split("```csv\n", 1)[1].split("```", 1)[0]
    (tmp_path / "survey.csv").write_text(text)
    zurich = {"lat_deg": 47.397742, "lon_deg": 8.545594, "alt_m": 488.0}
    sc = load(_scenario_file(tmp_path, "survey.csv", origin=zurich))
    assert sc.ids == ["n1", "n2"] and sc.radii.tolist() == [150.0, 200.0]
    assert 0 < np.hypot(*sc.centers.T).max() < 1000
