"""Local ENU metres <-> WGS84 degrees, through a pyproj azimuthal equidistant projection.

The projection is centred on the scenario's origin, so x is metres east and y metres north of it;
distance and azimuth from the origin are exact geodesics on the WGS84 ellipsoid, and distances
between two points 20 km out agree with the ellipsoid to about 2e-6 relative (the projection's
scale error grows as ρ²/6R²), far better than a GPS fix. Altitudes are not transformed here:
mission altitudes are metres above home (MAVLink's relative-altitude frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from pyproj import CRS, Geod, Transformer

from mavplan.errors import InputError

WGS84 = Geod(ellps="WGS84")
"""The WGS84 ellipsoid's geodesic solver (Karney's algorithm), for distances and circles."""

# No airfield lies below the Dead Sea shore (about −430 m) or above 9000 m.
ALT_RANGE_M = (-500.0, 9000.0)


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class Origin:
    """Geodetic origin of the local frame: WGS84 degrees and metres above mean sea level."""

    lat_deg: float = 47.397742
    lon_deg: float = 8.545594
    alt_m: float = 488.0

    def __post_init__(self) -> None:
        for name, value, bound in (
            ("lat_deg", self.lat_deg, 90.0),
            ("lon_deg", self.lon_deg, 180.0),
        ):
            if not _number(value) or abs(value) > bound:
                raise InputError(
                    f"origin.{name} must be a number within ±{bound:g}°, got {value!r}"
                )
        lo, hi = ALT_RANGE_M
        if not _number(self.alt_m) or not lo <= self.alt_m <= hi:
            raise InputError(
                f"origin.alt_m must be metres above mean sea level within [{lo:g}, {hi:g}], "
                f"got {self.alt_m!r}"
            )


@lru_cache(maxsize=16)
def _transformers(lat_deg: float, lon_deg: float) -> tuple[Transformer, Transformer]:
    """(ENU -> WGS84, WGS84 -> ENU) about (lat_deg, lon_deg), built once per origin: each pair
    costs tens of ms, and one plan's mission files need the frame three times. pyproj's
    Transformer is thread-safe (since 3.1), so the frames of one origin share it."""
    local = CRS.from_proj4(
        f"+proj=aeqd +lat_0={lat_deg!r} +lon_0={lon_deg!r} "
        "+x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
    )
    wgs84 = CRS.from_epsg(4326)
    return (
        Transformer.from_crs(local, wgs84, always_xy=True),
        Transformer.from_crs(wgs84, local, always_xy=True),
    )


class LocalFrame:
    """ENU metres about ``origin`` <-> WGS84 lat/lon degrees, vectorised over numpy arrays."""

    def __init__(self, origin: Origin) -> None:
        self.origin = origin
        self._to_geo, self._to_enu = _transformers(origin.lat_deg, origin.lon_deg)

    def to_geodetic(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """East/north metres -> (lat_deg, lon_deg); longitudes wrapped to [-180, 180)."""
        x, y = np.broadcast_arrays(np.asarray(x_m, float), np.asarray(y_m, float))
        lon, lat = self._to_geo.transform(x, y)
        lat, lon = np.asarray(lat, float), np.asarray(lon, float)
        bad = ~(np.isfinite(lat) & np.isfinite(lon))
        if bad.any():
            raise InputError(
                "local coordinates must be finite metres within the projection's range, "
                f"got x={float(x[bad].flat[0])!r}, y={float(y[bad].flat[0])!r}"
            )
        return lat, np.asarray((lon + 180.0) % 360.0 - 180.0)

    def to_enu(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg) -> east/north metres about the origin."""
        lat, lon = np.broadcast_arrays(np.asarray(lat_deg, float), np.asarray(lon_deg, float))
        bad_lat = ~(np.abs(lat) <= 90.0)
        if bad_lat.any():
            raise InputError(f"latitude must be within ±90°, got {float(lat[bad_lat][0])!r}")
        bad_lon = ~np.isfinite(lon)
        if bad_lon.any():
            raise InputError(f"longitude must be finite, got {float(lon[bad_lon][0])!r}")
        x, y = self._to_enu.transform(lon, lat)
        return np.asarray(x, float), np.asarray(y, float)

    def circle(self, x_m: float, y_m: float, radius_m: float, n: int = 72) -> np.ndarray:
        """Geodesic circle of ``radius_m`` about the local point (x, y): (n + 1, 2) array of
        (lat_deg, lon_deg), counter-clockwise seen from above, first vertex repeated last."""
        lat, lon = self.to_geodetic(x_m, y_m)
        return geodesic_circle(float(lat), float(lon), radius_m, n)


def geodesic_circle(lat_deg: float, lon_deg: float, radius_m: float, n: int = 72) -> np.ndarray:
    """Points at geodesic distance ``radius_m`` from (lat, lon): (n + 1, 2) array of (lat_deg,
    lon_deg), counter-clockwise seen from above (GeoJSON's right-hand rule), ring closed."""
    if not (_number(radius_m) and radius_m > 0):
        raise InputError(f"circle radius must be > 0 m, got {radius_m!r}")
    az = -np.linspace(0.0, 360.0, n, endpoint=False)  # decreasing azimuth = counter-clockwise
    lon, lat, _ = WGS84.fwd(np.full(n, lon_deg), np.full(n, lat_deg), az, np.full(n, radius_m))
    ring = np.column_stack([lat, (np.asarray(lon) + 180.0) % 360.0 - 180.0])
    return np.vstack([ring, ring[:1]])
