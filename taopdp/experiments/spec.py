"""Experiment grids: a spec file (TOML) → the list of runs it stands for.

A grid is scenarios × policies × coverages × seeds × backends; a scenario is a start time in the
ground-truth dataset, and every run of the grid lasts ``flights`` GV legs. The spec format
(``docs/experiments.md``)::

    name = "static"
    instance = "../instances/sioux-gv.json"        # relative paths: relative to the spec file
    dataset = "../instances/groundtruth/sioux-static-100h.npz"   # or "synthetic:SEED:INTERVALS"
    flights = 20
    policies = ["ours", "linear", "noinfo", "otop-rv"]
    coverages = [0, 25, 50, 75, 100]               # percent of edges with historical averages
    seeds = [0]                                    # coverage subsets (one run per seed at 0/100 %)
    backends = ["enum"]

    [scenarios]                                    # count, spacing and first start, in minutes
    count = 27
    spacing_min = 200
    first_min = 0                                  # or: starts_min = [0, 200, ...]

    [policy_params.ours]                           # optional, passed to the policy constructor
    curve = "paper"

    [policy_coverages]                             # optional: a policy at a subset of the coverages
    info-gain = [0, 100]

    time_limit = 10                                # optional: seconds per solve (default: the backend's)
    [policy_time_limits]                           # optional: a policy's own limit, seconds
    otop-rv = 30

    [paper]                                        # optional reference table (mean MAE per coverage)
    ours = [4.908, 4.718, 4.490, 4.381, 4.123]
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from taopdp.errors import TaopdpError


class SpecError(TaopdpError):
    """An experiment spec (file or flags) is malformed."""


#: Column labels of the paper's Tables II/III, in the paper's order.
POLICY_LABELS = {"ours": "Our Model", "linear": "Linear Info", "noinfo": "No Info", "otop-rv": "OTOP-RV",
                 "linear-d2": "Linear Info (D²)", "expected-error": "Expected Error",
                 "info-gain": "Info Gain"}


@dataclass(frozen=True)
class Scenario:
    """One monitoring window: ``start`` seconds after the dataset's first interval."""

    name: str
    start: float


@dataclass(frozen=True)
class RunSpec:
    """One cell of a grid: everything :func:`taopdp.monitoring.driver.run_policy` needs besides the
    instance and the ground truth."""

    scenario: str
    start: float
    policy: str
    coverage: float  # fraction 0..1
    seed: int
    backend: str
    flights: int
    policy_params: tuple[tuple[str, Any], ...] = ()
    #: seconds per solve (``None``: the backend's default limit)
    time_limit: float | None = None

    def params_dict(self) -> dict[str, Any]:
        return dict(self.policy_params)


@dataclass(frozen=True)
class GridSpec:
    """A grid; build it with :func:`load_spec` or directly (all times in seconds)."""

    name: str
    instance: str
    dataset: str
    scenarios: tuple[Scenario, ...]
    flights: int = 20
    policies: tuple[str, ...] = ("ours", "linear", "noinfo", "otop-rv")
    coverages: tuple[float, ...] = (0.0,)
    seeds: tuple[int, ...] = (0,)
    backends: tuple[str, ...] = ("enum",)
    policy_params: dict[str, dict[str, Any]] = field(default_factory=dict)
    paper: dict[str, tuple[float, ...]] = field(default_factory=dict)
    description: str = ""
    #: optional: policy -> the coverages (fractions) it runs at (default: all of ``coverages``)
    policy_coverages: dict[str, tuple[float, ...]] = field(default_factory=dict)
    #: optional: seconds per solve of every run (``None``: each backend's default limit)
    time_limit: float | None = None
    #: optional: policy -> its own seconds per solve (over ``time_limit``)
    policy_time_limits: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.flights, bool) or not isinstance(self.flights, int) or self.flights < 1:
            raise SpecError(f"flights must be a positive integer, got {self.flights!r}")
        for what in ("scenarios", "policies", "coverages", "seeds", "backends"):
            if not getattr(self, what):
                raise SpecError(f"{what} must not be empty")
            vals = getattr(self, what)
            if len(set(vals)) != len(vals):
                raise SpecError(f"{what} has duplicates: {list(vals)}")
        for c in self.coverages:
            if not 0.0 <= c <= 1.0:
                raise SpecError(f"coverage must be a fraction in [0, 1], got {c!r}")
        names = [s.name for s in self.scenarios]
        if len(set(names)) != len(names):
            raise SpecError("scenario names must be unique")
        for s in self.scenarios:
            if not (math.isfinite(s.start) and s.start >= 0):
                raise SpecError(f"scenario {s.name!r}: start must be >= 0 s, got {s.start!r}")
        for pol, covs in self.policy_coverages.items():
            if pol not in self.policies:
                raise SpecError(f"policy_coverages.{pol}: not one of the grid's policies {list(self.policies)}")
            extra = [c for c in covs if c not in self.coverages]
            if extra or not covs:
                raise SpecError(f"policy_coverages.{pol}: needs a non-empty subset of the coverages, "
                                f"got {[100 * c for c in covs]}")
        for where, limit in [("time_limit", self.time_limit),
                             *((f"policy_time_limits.{p}", t) for p, t in self.policy_time_limits.items())]:
            if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float))
                                      or not (math.isfinite(limit) and limit > 0)):
                raise SpecError(f"{where}: expected seconds > 0, got {limit!r}")
        for pol in self.policy_time_limits:
            if pol not in self.policies:
                raise SpecError(f"policy_time_limits.{pol}: not one of the grid's policies {list(self.policies)}")
        for pol in self.paper:
            if len(self.paper[pol]) != len(self.coverages):
                raise SpecError(f"paper.{pol}: needs one value per coverage ({len(self.coverages)}), "
                                f"got {len(self.paper[pol])}")

    def seeds_for(self, coverage: float) -> tuple[int, ...]:
        """Seeds run at ``coverage``: all of them, except at 0 % and 100 %, where the coverage
        subset does not depend on the seed and only the first seed runs (the others would repeat
        the same run and count it several times in the statistics), unless the backends are not
        deterministic (anything but ``enum``)."""
        if coverage in (0.0, 1.0) and all(b == "enum" for b in self.backends):
            return self.seeds[:1]
        return self.seeds

    def coverages_for(self, policy: str) -> tuple[float, ...]:
        """Coverages ``policy`` runs at (``policy_coverages``, else all)."""
        return tuple(c for c in self.coverages if c in self.policy_coverages.get(policy, self.coverages))

    def time_limit_for(self, policy: str) -> float | None:
        """Seconds per solve in the runs of ``policy`` (``policy_time_limits``, else ``time_limit``)."""
        limit = self.policy_time_limits.get(policy, self.time_limit)
        return None if limit is None else float(limit)

    @property
    def n_runs(self) -> int:
        per_pol = sum(len(self.seeds_for(c)) for p in self.policies for c in self.coverages_for(p))
        return len(self.scenarios) * per_pol * len(self.backends)

    def runs(self) -> list[RunSpec]:
        """The grid's runs, scenario-major (the order of the results table)."""
        out = []
        for sc in self.scenarios:
            for pol in self.policies:
                params = tuple(sorted(self.policy_params.get(pol, {}).items()))
                limit = self.time_limit_for(pol)
                for cov in self.coverages_for(pol):
                    for seed in self.seeds_for(cov):
                        for be in self.backends:
                            out.append(RunSpec(sc.name, sc.start, pol, cov, seed, be, self.flights, params,
                                               limit))
        return out

    def with_overrides(self, **kw: Any) -> GridSpec:
        """This spec with the non-``None`` keyword values replaced (CLI flags over the file);
        ``policy_coverages`` and ``policy_time_limits`` keep the policies (and coverages) that
        remain, and a new ``time_limit`` replaces every policy's own limit."""
        kw = {k: v for k, v in kw.items() if v is not None}
        pols = kw.get("policies", self.policies)
        if "policy_coverages" not in kw:
            covs = kw.get("coverages", self.coverages)
            pc = {p: tuple(c for c in cs if c in covs) for p, cs in self.policy_coverages.items() if p in pols}
            kw["policy_coverages"] = {p: cs for p, cs in pc.items() if cs}
        if "policy_time_limits" not in kw:
            kw["policy_time_limits"] = ({} if "time_limit" in kw else
                                        {p: t for p, t in self.policy_time_limits.items() if p in pols})
        return replace(self, **kw)


def scenario_starts(count: int, spacing: float, first: float = 0.0) -> tuple[Scenario, ...]:
    """``count`` scenarios ``spacing`` seconds apart from ``first``, named ``s00``, ``s01``, …"""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise SpecError(f"scenario count must be a positive integer, got {count!r}")
    if not (spacing >= 0 and first >= 0):
        raise SpecError("scenario spacing and first start must be >= 0")
    width = max(2, len(str(count - 1)))
    return tuple(Scenario(f"s{k:0{width}d}", first + k * spacing) for k in range(count))


# ---------------------------------------------------------------------------------------------
# TOML
# ---------------------------------------------------------------------------------------------

_TOP = ("name", "description", "instance", "dataset", "flights", "policies", "coverages", "seeds",
        "backends", "scenarios", "policy_params", "paper", "policy_coverages", "time_limit",
        "policy_time_limits")


def load_spec(path: str | Path) -> GridSpec:
    """Read a TOML spec; relative ``instance``/``dataset`` paths are taken relative to the file."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise SpecError(f"{p}: spec file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{p}: cannot read spec ({exc.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{p}: not valid TOML ({exc})") from None
    try:
        return spec_from_dict(data, base=p.parent)
    except SpecError as exc:
        raise SpecError(f"{p}: {exc}") from None


def _resolve(value: str, base: Path | None) -> str:
    if value.startswith("synthetic") or base is None or Path(value).is_absolute():
        return value
    return str(base / value)


#: information-loss curve presets; any other ``curve`` value is a calibration file (``FILE[:fit]``)
CURVE_PRESETS = ("paper", "linear", "none")


def _resolve_curve(params: dict[str, Any], base: Path | None) -> dict[str, Any]:
    """A calibration file named by ``curve`` (or an error model named by ``model``) is, like
    ``instance``, relative to the spec file."""
    curve = params.get("curve")
    if isinstance(curve, str) and curve not in CURVE_PRESETS:
        path, sep, fit = curve.partition(":")
        params["curve"] = _resolve(path, base) + sep + fit
    model = params.get("model")  # expected-error: a calibrated error model file
    if isinstance(model, str):
        params["model"] = _resolve(model, base)
    return params


def spec_from_dict(data: dict[str, Any], base: Path | None = None) -> GridSpec:
    """Validate the TOML structure (percent coverages, minutes) and build a :class:`GridSpec`."""
    for k in data:
        if k not in _TOP:
            raise SpecError(f"unknown field {k!r} (expected one of {', '.join(_TOP)})")

    def need(key: str, kind: type | tuple[type, ...]):
        if key not in data:
            raise SpecError(f"required field {key!r} is missing")
        v = data[key]
        if not isinstance(v, kind) or isinstance(v, bool):
            raise SpecError(f"{key}: expected {getattr(kind, '__name__', kind)}, got {v!r}")
        return v

    def str_list(key: str, default: tuple[str, ...]) -> tuple[str, ...]:
        v = data.get(key, list(default))
        if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
            raise SpecError(f"{key}: expected a list of names, got {v!r}")
        return tuple(v)

    def num_list(key: str, default: list) -> list[float]:
        v = data.get(key, default)
        if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                              for x in v):
            raise SpecError(f"{key}: expected a list of numbers, got {v!r}")
        return v

    sc = data.get("scenarios")
    if not isinstance(sc, dict):
        raise SpecError("[scenarios] table is missing (count, spacing_min, first_min or starts_min)")
    allowed = ("count", "spacing_min", "first_min", "starts_min")
    for k in sc:
        if k not in allowed:
            raise SpecError(f"scenarios: unknown field {k!r} (expected one of {', '.join(allowed)})")
    if "starts_min" in sc:
        starts = sc["starts_min"]
        if (not isinstance(starts, list) or not starts
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in starts)):
            raise SpecError(f"scenarios.starts_min: expected a list of minutes, got {starts!r}")
        scenarios = tuple(Scenario(f"s{k:02d}", 60.0 * float(x)) for k, x in enumerate(starts))
    else:
        count = sc.get("count")
        spacing = sc.get("spacing_min")
        if not isinstance(count, int) or isinstance(count, bool) or not isinstance(spacing, (int, float)):
            raise SpecError("scenarios: need count (integer) and spacing_min (minutes), or starts_min")
        scenarios = scenario_starts(count, 60.0 * spacing, 60.0 * float(sc.get("first_min", 0)))

    covs = num_list("coverages", [0])
    for c in covs:
        if not 0 <= c <= 100:
            raise SpecError(f"coverages: percentages 0..100, got {c!r}")
    seeds = num_list("seeds", [0])
    if not all(isinstance(s, int) for s in seeds):
        raise SpecError(f"seeds: expected integers, got {seeds!r}")
    pp = data.get("policy_params", {})
    if not isinstance(pp, dict) or not all(isinstance(v, dict) for v in pp.values()):
        raise SpecError("policy_params: expected tables [policy_params.NAME]")
    paper = data.get("paper", {})
    if not isinstance(paper, dict):
        raise SpecError("paper: expected a table of policy = [MAE per coverage]")
    paper_t: dict[str, tuple[float, ...]] = {}
    for pol, vals in paper.items():
        if not isinstance(vals, list) or not all(isinstance(x, (int, float)) for x in vals):
            raise SpecError(f"paper.{pol}: expected a list of numbers")
        paper_t[pol] = tuple(float(x) for x in vals)
    pc = data.get("policy_coverages", {})
    if not isinstance(pc, dict) or not all(
            isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
            for v in pc.values()):
        raise SpecError("policy_coverages: expected a table of policy = [percentages]")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SpecError("description: expected a string")
    ptl = data.get("policy_time_limits", {})
    if not isinstance(ptl, dict):
        raise SpecError("policy_time_limits: expected a table of policy = seconds")
    return GridSpec(
        name=need("name", str),
        instance=_resolve(need("instance", str), base),
        dataset=_resolve(need("dataset", str), base),
        scenarios=scenarios,
        flights=need("flights", int) if "flights" in data else 20,
        policies=str_list("policies", ("ours", "linear", "noinfo", "otop-rv")),
        coverages=tuple(float(c) / 100.0 for c in covs),
        seeds=tuple(int(s) for s in seeds),
        backends=str_list("backends", ("enum",)),
        policy_params={k: _resolve_curve(dict(v), base) for k, v in pp.items()},
        paper=paper_t,
        description=description,
        policy_coverages={k: tuple(float(c) / 100.0 for c in v) for k, v in pc.items()},
        time_limit=data.get("time_limit"),
        policy_time_limits=dict(ptl),
    )


def parse_list(text: str, what: str) -> tuple[str, ...]:
    """``"a,b, c"`` → ``("a", "b", "c")`` (CLI flags)."""
    items = tuple(x.strip() for x in text.split(",") if x.strip())
    if not items:
        raise SpecError(f"--{what}: expected a comma-separated list, got {text!r}")
    return items


def parse_percentages(text: str, what: str = "coverages") -> tuple[float, ...]:
    """``"0,25,50"`` (percent, ``%`` allowed) → fractions."""
    out = []
    for x in parse_list(text, what):
        try:
            v = float(x.rstrip("%"))
        except ValueError:
            raise SpecError(f"--{what}: expected percentages 0..100, got {x!r}") from None
        if not 0 <= v <= 100:
            raise SpecError(f"--{what}: expected percentages 0..100, got {x!r}")
        out.append(v / 100.0)
    return tuple(out)


def parse_ints(text: str, what: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in parse_list(text, what))
    except ValueError:
        raise SpecError(f"--{what}: expected integers, got {text!r}") from None
