"""The sweep file format (TOML): a base scene, what to vary, what to record. Validated like a
scene file (pydantic, strict, unknown keys are errors); every error names the file, the key,
the value and what is allowed. ``docs/design/sweeps.md`` describes the format with examples.

A case is a dict of scene overrides, dotted keys as ``lamella run --set KEY.PATH=VALUE``; the
scene of a case is ``lamella.scene.load_scene(scene, {**set, **case})``, the same code path as
``lamella run --set``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from lamella.scene.load import (
    QUALITIES,
    SceneError,
    describe_error,
    load_scene,
    preset_path,
    read_toml,
)
from lamella.scene.schema import Count, Finite, NonNegative, Positive, Table
from lamella.sweeps.laws import check_expression
from lamella.sweeps.summaries import check_series

__all__ = ["MAX_CASES", "SweepError", "SweepFile", "expand_cases", "load_sweep"]

MAX_CASES = 100
"""The most cases a sweep may create without ``--yes`` (``yes=True``)."""


class SweepError(ValueError):
    """A sweep that cannot be used (bad file, too many cases, an output folder holding another
    sweep), with a message that says where and why (exit 2)."""


class SweepInfo(Table):
    """[sweep]: what the study is and the scene it starts from."""

    name: str = Field(description="The sweep's name (in the table and the plots).")
    description: str = Field("", description="What the study measures.")
    scene: str = Field(description="The base scene: a preset name (lamella scenes) or a scene "
                       "file, relative to the sweep file.")
    quality: Literal[QUALITIES] = Field(  # type: ignore[valid-type]
        "default", description="The preset's variant ('default' or 'paper').")
    frames: Count | None = Field(None, description="Frames of every case (default: the "
                                 "scene's output.frames).")


class Range(Table):
    """A grid axis given as a range: ``num`` values from ``start`` to ``stop`` (both included),
    in the unit of the scene key."""

    start: Finite = Field(description="First value, in the key's unit.")
    stop: Finite = Field(description="Last value, in the key's unit.")
    num: Count = Field(description="How many values (1 or more).")
    spacing: Literal["linear", "log"] = Field("linear", description="Evenly spaced values or "
                                              "evenly spaced logarithms (start, stop > 0).")

    @model_validator(mode="after")
    def _log_positive(self) -> Range:
        if self.spacing == "log" and min(self.start, self.stop) <= 0:
            raise ValueError("spacing 'log' needs start > 0 and stop > 0")
        return self

    def values(self) -> list[float]:
        if self.spacing == "log":
            return [float(v) for v in np.geomspace(self.start, self.stop, self.num)]
        return [float(v) for v in np.linspace(self.start, self.stop, self.num)]


class SampleRange(Table):
    """A sampled key's interval [low, high), in the unit of the scene key."""

    low: Finite = Field(description="Lower end, in the key's unit.")
    high: Finite = Field(description="Upper end, in the key's unit (> low).")
    spacing: Literal["linear", "log"] = Field("linear", description="Uniform in the value or "
                                              "in its logarithm (low > 0).")

    @model_validator(mode="after")
    def _ordered(self) -> SampleRange:
        if not self.high > self.low:
            raise ValueError(f"an empty range: high {self.high} is not above low {self.low}")
        if self.spacing == "log" and self.low <= 0:
            raise ValueError("spacing 'log' needs low > 0")
        return self

    def scale(self, unit: np.ndarray) -> list[float]:
        if self.spacing == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return [float(v) for v in np.exp(lo + unit * (hi - lo))]
        return [float(v) for v in self.low + unit * (self.high - self.low)]


class Sample(Table):
    """[vary.sample]: ``count`` cases drawn at random or by a Latin hypercube, reproducibly."""

    method: Literal["random", "latin_hypercube"] = Field(description="Independent uniform "
                                                         "draws, or one per stratum per key.")
    count: Count = Field(description="How many cases.")
    seed: Annotated[int, Field(strict=True, ge=0)] = Field(0, description="Seed of the draw.")
    ranges: dict[str, SampleRange] = Field(description="Scene key -> its interval.")


class Vary(Table):
    """[vary]: exactly one of ``grid`` (every combination), ``cases`` (a list) or ``sample``."""

    grid: dict[str, Any] | None = Field(None, description="Scene key (in quotes, e.g. "
                                             "\"film.thickness\") -> an array of values or a "
                                             "range table; every combination is a case.")
    cases: list[dict[str, Any]] | None = Field(None, description="One table of scene keys -> "
                                               "values per case.")
    sample: Sample | None = Field(None, description="Random or Latin-hypercube cases.")

    @model_validator(mode="after")
    def _one(self) -> Vary:
        given = [n for n in ("grid", "cases", "sample") if getattr(self, n) is not None]
        if len(given) != 1:
            raise ValueError(f"gives {', '.join(given) or 'none'}; allowed: exactly one of "
                             "grid, cases, sample")
        return self


class Summary(Table):
    """[record.NAME]: one number per case from a series of the run folder."""

    series: str = Field(description="A diagnostics key of run.json's frames ('max_speed', "
                        "'gas_pressure_excess[0]', 'events.ruptures'; SI units as in "
                        "Simulation.diagnostics) or a frame measure 'frame:hole_radius' (m), "
                        "'frame:l2_amplitude' (m), 'frame:mean_radius' (m).")
    stat: Literal["first", "last", "min", "max", "mean", "slope", "frequency",
                  "angular_frequency"] = Field(
        description="The series' first, last, min, max or mean value (its unit), 'slope' of a "
        "straight-line fit against time (its unit per s), 'frequency' (Hz) or "
        "'angular_frequency' (rad/s) of its oscillation from zero crossings.")
    from_time: NonNegative = Field(0.0, description="Use frames at t >= this, s.")
    to_time: Positive | None = Field(None, description="Use frames at t <= this, s.")
    values_between: tuple[Finite, Finite] | None = Field(
        None, description="Use only frames whose value lies in [low, high], in the series' unit "
        "(e.g. a hole radius range for the rim's speed).")
    unit: str = Field("", description="The summary's unit, for the table and the plots.")
    description: str = Field("", description="What it measures.")


class Law(Table):
    """[[laws]]: an analytic law y(x) overlaid on ``lamella sweep plot`` and tabled beside y."""

    x: str = Field(description="The varied scene key it is a function of.")
    y: str = Field(description="The summary (a [record] name) it predicts.")
    expression: str = Field(description="y as an expression of x (in the key's unit) and the "
                            "constants: + - * / **, numbers, sqrt exp log log10 sin cos abs min "
                            "max pi, and lamella.analytic's laws (coupled_shape_modes, "
                            "taylor_culick_speed, laplace_pressure, bubble_added_mass).")
    constants: dict[str, Finite] = Field(default_factory=dict, description="Named numbers the "
                                         "expression uses, SI units.")
    label: str = Field("", description="The legend's text.")


class Convergence(Table):
    """[convergence]: the observed order of a summary's error against a varied key."""

    key: str = Field(description="The varied scene key (a spacing, m).")
    summary: str = Field(description="The [record] name whose error is measured.")
    reference: str = Field(description="The exact value, an expression of the constants (as "
                           "in [[laws]], without x).")
    constants: dict[str, Finite] = Field(default_factory=dict, description="Named numbers, SI.")


class SweepFile(Table):
    """A sweep file."""

    schema_version: Literal[1] = Field(description="The sweep format's version: 1.")
    sweep: SweepInfo
    set: dict[str, Any] = Field(default_factory=dict, description="Scene overrides of every "
                                "case (dotted keys, as --set).")
    vary: Vary
    record: dict[str, Summary] = Field(default_factory=dict, description="Summary name -> how "
                                       "to compute it.")
    laws: list[Law] = Field(default_factory=list)
    convergence: Convergence | None = None


def _problems(spec: SweepFile, keys: list[str]) -> list[str]:
    """What is wrong across tables (lines without the file name)."""
    out, vary = [], spec.vary
    if vary.grid is not None:
        if not vary.grid:
            out.append("vary.grid: no key; allowed: at least one scene key")
        for key, axis in vary.grid.items():
            where = f'vary.grid."{key}"'
            if isinstance(axis, list) and not axis:
                out.append(f"{where}: [] is an empty array; allowed: at least one value")
            elif isinstance(axis, dict):
                if not {"start", "stop", "num"} & set(axis):
                    out.append(f"{where}: {axis!r} is a table without start, stop, num; "
                               "allowed: an array of values or a range table {start, stop, "
                               "num, spacing}; a dotted scene key goes in quotes: "
                               '"film.thickness" = [...]')
                    continue
                try:
                    Range.model_validate(axis)
                except ValidationError as exc:
                    out.extend(describe_error(e, where, Range) for e in exc.errors())
            elif not isinstance(axis, list):
                out.append(f"{where}: {axis!r} is a single value; allowed: an array of values "
                           "or a range table {start, stop, num, spacing}")
    if vary.cases is not None:
        if not vary.cases:
            out.append("vary.cases: [] is an empty array; allowed: at least one case")
        for k, case in enumerate(vary.cases):
            if not case:
                out.append(f"vary.cases[{k}]: an empty table; allowed: at least one scene key")
    if vary.sample is not None and not vary.sample.ranges:
        out.append("vary.sample.ranges: no key; allowed: at least one scene key")
    for key in keys:
        if key in spec.set:
            out.append(f"vary: {key!r} is also in [set]; allowed: a key in one of them")
    for name, summary in spec.record.items():
        problem = check_series(summary.series)
        if problem:
            out.append(f"record.{name}.series: {summary.series!r}: {problem}")
    for k, law in enumerate(spec.laws):
        if law.x not in keys:
            out.append(f"laws[{k}].x: {law.x!r} is not a varied key; allowed: "
                       f"{', '.join(keys)}")
        if law.y not in spec.record:
            out.append(f"laws[{k}].y: {law.y!r} is not a [record] name; allowed: "
                       f"{', '.join(spec.record) or '(none recorded)'}")
        problem = check_expression(law.expression, {"x", *law.constants})
        if problem:
            out.append(f"laws[{k}].expression: {law.expression!r}: {problem}")
    c = spec.convergence
    if c is not None:
        if c.key not in keys:
            out.append(f"convergence.key: {c.key!r} is not a varied key; allowed: "
                       f"{', '.join(keys)}")
        if c.summary not in spec.record:
            out.append(f"convergence.summary: {c.summary!r} is not a [record] name; allowed: "
                       f"{', '.join(spec.record) or '(none recorded)'}")
        problem = check_expression(c.reference, set(c.constants))
        if problem:
            out.append(f"convergence.reference: {c.reference!r}: {problem}")
    return out


def varied_keys(spec: SweepFile) -> list[str]:
    """The scene keys the sweep varies, in the file's order."""
    vary = spec.vary
    if vary.grid is not None:
        return list(vary.grid)
    if vary.sample is not None:
        return list(vary.sample.ranges)
    keys: dict[str, None] = {}
    for case in vary.cases or []:
        keys.update(dict.fromkeys(case))
    return list(keys)


def expand_cases(spec: SweepFile) -> list[dict[str, Any]]:
    """The cases of ``spec`` in order: dicts of scene key -> value (overrides of [set])."""
    vary = spec.vary
    if vary.grid is not None:
        axes = [Range.model_validate(a).values() if isinstance(a, dict) else list(a)
                for a in vary.grid.values()]
        return [dict(zip(vary.grid, combo, strict=True)) for combo in itertools.product(*axes)]
    if vary.cases is not None:
        return [dict(case) for case in vary.cases]
    sample = vary.sample
    rng = np.random.default_rng(sample.seed)
    n, keys = sample.count, list(sample.ranges)
    if sample.method == "random":
        unit = rng.random((len(keys), n))
    else:  # one draw in each of n strata per key, the strata shuffled independently per key
        unit = np.stack([(rng.permutation(n) + rng.random(n)) / n for _ in keys])
    columns = [sample.ranges[key].scale(unit[j]) for j, key in enumerate(keys)]
    return [{key: columns[j][i] for j, key in enumerate(keys)} for i in range(n)]


def resolve_scene(spec: SweepFile, sweep_path: Path) -> str:
    """The base scene as ``load_scene`` takes it: a scene file (absolute, so that cluster
    workers find it on a shared file system) relative to the sweep file, else a preset name."""
    name = spec.sweep.scene
    candidate = (sweep_path.parent / name).resolve()
    if name.endswith(".toml") or candidate.is_file():
        return str(candidate)
    return name


def load_sweep(path: str | Path, *, yes: bool = False) -> tuple[SweepFile, list[dict], str]:
    """The validated sweep of the file at ``path``, its cases and the base scene; SweepError
    (one line per problem, naming the file, the key, the value and what is allowed) for a bad
    file, an unknown scene key or a bad value in any case, or more than ``MAX_CASES`` cases
    without ``yes``."""
    path = Path(path)
    source = str(path)
    try:
        raw = read_toml(path, "sweep")
    except SceneError as exc:
        raise SweepError(str(exc)) from None
    try:
        spec = SweepFile.model_validate(raw)
    except ValidationError as exc:
        raise SweepError("\n".join(describe_error(e, source, SweepFile) for e in exc.errors())
                         ) from None
    keys = varied_keys(spec)
    problems = _problems(spec, keys)
    if problems:
        raise SweepError("\n".join(f"{source}: {line}" for line in problems))
    cases = expand_cases(spec)
    if len(cases) > MAX_CASES and not yes:
        raise SweepError(f"{source}: vary makes {len(cases)} cases, more than {MAX_CASES}; "
                         "pass --yes (yes=True) to run them all, or vary fewer values")
    scene = resolve_scene(spec, path)
    if spec.sweep.scene.endswith(".toml") and not Path(scene).is_file():
        raise SweepError(f"{source}: sweep.scene: {spec.sweep.scene!r}: no such scene file "
                         f"({scene}); allowed: a preset name or a scene file relative to the "
                         "sweep file")
    if not Path(scene).is_file():
        try:
            preset_path(scene, spec.sweep.quality)
        except SceneError as exc:
            raise SweepError(f"{source}: sweep.scene: {exc}") from None
    for k, case in enumerate(cases):  # the checks of `lamella run --set`, before any run
        try:
            load_scene(scene, {**spec.set, **case}, spec.sweep.quality)
        except SceneError as exc:
            where = ", ".join(f"{key} = {value!r}" for key, value in case.items())
            raise SweepError("\n".join(f"{source}: case {k} ({where}): {line}"
                                       for line in str(exc).splitlines())) from None
    return spec, cases, scene


def runs_hash(spec: SweepFile, cases: list[dict], scene: str) -> str:
    """SHA-256 of what decides the runs (scene, quality, frames, [set], the cases): an output
    folder belongs to one such sweep. [record], [[laws]] and [convergence] may change between
    invocations (the summaries are computed again)."""
    text = json.dumps({"scene": scene, "quality": spec.sweep.quality,
                       "frames": spec.sweep.frames, "set": spec.set, "cases": cases},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def record_hash(spec: SweepFile) -> str:
    """SHA-256 of [record]: a case's stored summaries are reused while it is unchanged."""
    text = json.dumps({k: v.model_dump(mode="json") for k, v in spec.record.items()},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()
