"""A stability-map job as the ``map`` command and scripts ask for it: case, families, grid, source of c, k."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ..master import ConfigError, parse_range, split_assignment
from .cases import apply_value, build_case, family, identified_case
from .linearize import linearize_fmu
from .maps import Family, MapGrid, MapResult, compute, plot, write_csv

MAP_ID_SPEED_KMH = 40.0        # identification speed of a joint FMU for the map


@dataclass(frozen=True)
class MapRequest:
    """A map: load case, joint c and k (text with units allowed), ``--set``/``--vary`` texts, grid."""

    load: str = "empty"
    c: object = "0"
    k: object = "0"
    sets: tuple = ()
    vary: tuple = ()
    v0: str = "0:150:301"
    c3: str = "50e3:300e3:251"
    #: c, k identified from an FMU (taken as they are, a negative one included), not typed
    identified: bool = False


@dataclass(frozen=True)
class MapOutput:
    """The computed families, where c and k came from ('' if given) and the threshold count."""

    results: list
    source: str

    @property
    def n_points(self) -> int:
        return sum(len(th.v_kmh) for r in self.results for th in r.curves.values())


def ck_from_json(path) -> tuple[float, float, str]:
    """c, k [SI] and a source text from a ``buscosim linearize`` JSON file."""
    try:
        lin = json.loads(Path(path).read_text())
        c, k = float(lin["c_nms_per_rad"]), float(lin["k_nm_per_rad"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"--from {path}: not a linearize JSON ({exc})") from None
    return c, k, f"c, k from {path} ({lin.get('source', '?')})"


def ck_from_fmu(joint, load: str, speed_kmh: float = MAP_ID_SPEED_KMH) -> tuple[float, float, str]:
    """c, k identified from a joint FMU (:class:`cosim.bus.jointdrive.JointSpec`) at 0.1°."""
    lin = linearize_fmu(joint, load, speed_kmh, (0.05, 0.5, 2.0), [0.1]).linearization
    eq = lin.equivalent()
    return eq.c_nms_per_rad, eq.k_nm_per_rad, (
        f"c, k identified from {joint.fmu} at {eq.frequency_hz:.3g} Hz, {speed_kmh:g} km/h")


def _identified_base(req: MapRequest):
    case = identified_case(req.load, req.c, req.k)
    for item in req.sets:
        case = apply_value(case, *split_assignment(item))
    return case


def stability_map(req: MapRequest, csv_path=None, plot_path=None, source: str = "") -> MapOutput:
    """Compute the families of ``req`` (one 'base' family without ``vary``); write CSV and plot."""
    base = build_case(req.load, req.c, req.k, req.sets) if not req.identified else \
        _identified_base(req)
    grid = MapGrid.from_ranges(parse_range(req.v0, "km/h", "--v0"),
                               parse_range(req.c3, "N/rad", "--c3"))
    families = [Family(*family(base, spec)) for spec in req.vary] or \
        [Family("base", (("base", base),))]
    results: list[MapResult] = [compute(f, grid, base) for f in families]
    if csv_path:
        write_csv(results, csv_path)
    if plot_path:
        title = f"load {req.load}, c = {base.c:g} N m s/rad, k = {base.k:g} N m/rad"
        plot(results[0], plot_path, title + (f"\n{source}" if source else ""))
    return MapOutput(results, source)
