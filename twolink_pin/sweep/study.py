"""A study: one arm, a set of points (grid, list or random samples), the integration
settings and what to keep.  Its description is plain JSON and its identity a hash of
that description, so a store can tell whether it holds this study or another one."""

from __future__ import annotations

import hashlib
import json
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..checks import integer, joint_vector, positive
from ..errors import ParameterError
from ..model.arm import Arm
from ..model.parameters import Spring, TwoLinkParameters
from ..simulation.batch.engine import MAX_MOTION_STEPS
from ..work import check_work
from .grid import (
    MAX_POINTS,
    PARAMETER_VARIABLES,
    Grid,
    Region,
    Space,
    check_points,
    chunk_grid,
    chunk_region,
    chunk_shape,
    parse_variable,
    space_from_dict,
)
from .quantities import check_keep

FORMAT = "twolink-sweep/1"

#: Motion-steps a chunk (one Dask task) aims at by default: about 0.4 s on the compiled
#: kernel on one core (42-48 ns a motion-step measured with the flip observer), so a
#: chunk's fixed cost (a few ms of Dask's task handling and the chunk's store writes,
#: under 1 ms of simulate_batch's time-step check) stays a few per cent of its compute
#: (benchmarks/flip_map.py measures the fraction); a 512 x 512 map of 1000 steps still
#: splits into 32 chunks, so every worker of a small cluster stays busy to the end.
CHUNK_MOTION_STEPS = 2**23
#: Bytes a chunk's arrays may take by default (:func:`default_chunk_points`): with the
#: library's own working arrays (bounded by simulate_batch's chunking) and the imports,
#: a worker's memory stays near that of one simulate_batch call of this size.
CHUNK_BYTES = 2**26


def default_chunk_points(steps: float, samples: int, nv: int) -> int:
    """Points of a chunk by default: :data:`CHUNK_MOTION_STEPS` motion-steps of ``steps``
    steps each, but fewer when the chunk's arrays would exceed :data:`CHUNK_BYTES`: at most
    ``samples (2 nv + 8) + 8 nv + 32`` float64 a point (the sampled states, energies and
    ledgers of simulate_batch, the energy drift's two temporaries of the energies, the
    initial states, the observer and the kept arrays).  A worker then holds about
    CHUNK_BYTES of chunk arrays at a time, whatever ``samples`` is."""
    per_point = 8 * (samples * (2 * nv + 8) + 8 * nv + 32)
    return max(1, int(min(CHUNK_MOTION_STEPS / max(1.0, steps), CHUNK_BYTES // per_point)))

#: Kinds of variables that change the arm (the rest change the initial state).
ARM_KINDS = ("k", "q0", "d") + PARAMETER_VARIABLES

# lower bounds of the variables that have one: (bound, strict)
_LOWER_BOUNDS: dict[str, tuple[float, bool]] = {
    "k": (0.0, False), "d": (0.0, False), "l1": (0.0, True), "l2": (0.0, True), "m1": (0.0, True),
    "m2": (0.0, True), "I1": (0.0, False), "I2": (0.0, False), "g": (0.0, False),
}


def arm_spec(arm: Arm) -> dict[str, Any]:
    """A JSON description from which :func:`arm_from_spec` rebuilds the same arm on any
    machine: the parameters (or the URDF text), springs, damping and gravity."""
    spec: dict[str, Any] = {
        "springs": [[float(s.stiffness), float(s.rest_angle)] for s in arm.springs],
        "damping": [float(d) for d in arm.damping],
        "gravity": float(arm.gravity),
    }
    if arm.parameters is not None:
        spec["parameters"] = {k: float(v) for k, v in asdict(arm.parameters).items()}
    else:
        spec["urdf"] = arm.urdf
        spec["source"] = arm.source
    return spec


def arm_from_spec(spec: dict[str, Any]) -> Arm:
    """Inverse of :func:`arm_spec`."""
    from ..urdf_io.loading import load_arm

    springs = [Spring(k, q0) for k, q0 in spec["springs"]]
    if "parameters" in spec:
        return load_arm(TwoLinkParameters(**spec["parameters"]), springs=springs, damping=spec["damping"])
    return load_arm(spec["urdf"], springs=springs, damping=spec["damping"], gravity=spec["gravity"])


def _float_tuple(x: Any, joint_names: Sequence[str], name: str) -> tuple[float, ...]:
    """One finite number per joint (zeros for ``None``), read by :func:`~..checks.joint_vector`."""
    return tuple(joint_vector(np.zeros(len(joint_names)) if x is None else x, name, joint_names).tolist())


def _variable_values(space: Space, name: str) -> np.ndarray:
    """Every value ``name`` takes in ``space`` (for a random variable, its two bounds)."""
    data = space.to_dict()
    if data["kind"] == "grid":
        return np.asarray(next(a["values"] for a in data["axes"] if a["name"] == name))
    if data["kind"] == "list":
        j = data["names"].index(name)
        return np.asarray([row[j] for row in data["table"]])
    low, high = next((b[1], b[2]) for b in data["bounds"] if b[0] == name)
    return np.asarray([low, high])


@dataclass(frozen=True, eq=False)
class Study:
    """Everything that decides a study's results.

    Attributes:
        arm: :func:`arm_spec` of the base arm; arm variables (kI, q0I, dI, parameters)
            change it per point.
        space: The points (:class:`Grid`, :class:`PointList` or :class:`RandomSamples`).
        t_final: Duration of every motion [s].
        dt: Fixed integration step [s].
        keep: Kept quantities (see :data:`~twolink_pin.sweep.quantities.QUANTITIES`).
        method: Integrator of :func:`~twolink_pin.simulate_batch` (``"rk4"``, ...).
        samples: Sample times of each motion for ``energy_drift`` (>= 2, evenly spaced).
        q0: Initial angles [rad] where no ``qI`` variable is swept, ``(nv,)``.
        v0: Initial velocities [rad/s] where no ``vI`` variable is swept, ``(nv,)``.
        chunk: Points per task along each axis of ``space.shape``.
        backend: ``simulate_batch`` backend (``"auto"``, ``"closed-form"``, ``"pinocchio"``).
    """

    arm: dict[str, Any]
    space: Space
    t_final: float
    dt: float
    keep: tuple[str, ...]
    method: str = "rk4"
    samples: int = 11
    q0: tuple[float, ...] = ()
    v0: tuple[float, ...] = ()
    chunk: tuple[int, ...] = ()
    backend: str = "auto"
    _arm: Arm | None = field(default=None, repr=False, compare=False)
    _id: str | None = field(default=None, repr=False, compare=False)

    @classmethod
    def create(
        cls,
        arm: Arm,
        space: Space,
        *,
        t_final: float,
        dt: float,
        keep: Sequence[str] = ("flip_time",),
        method: str = "rk4",
        samples: int = 11,
        q0: Sequence[float] | None = None,
        v0: Sequence[float] | None = None,
        chunk_points: int | None = None,
        backend: str = "auto",
        max_points: int = MAX_POINTS,
    ) -> Study:
        """Validate and build a study on ``arm``.

        ``max_points`` bounds the points (motions) of ``space`` (default
        :data:`~twolink_pin.sweep.grid.MAX_POINTS`); ``chunk_points`` is the points of a
        task (default :func:`default_chunk_points` of the study's steps and samples).

        Raises:
            ParameterError: an unknown or out-of-range variable, a variable the arm does not
                have (joint 3 of a two-joint arm, ``m1`` of a URDF arm), bad times, an
                unknown method or backend, more than ``max_points`` points, or
                ``flip_time`` on an arm that is not the planar two-link arm.
        """
        check_points(space.size, f"the study's {space.kind} ({' x '.join(map(str, space.shape))})", max_points)
        if chunk_points is None:  # t_final, dt and samples read as validate() reads them
            steps = positive(t_final, "t_final", "s") / positive(dt, "dt", "s")
            kept = integer(samples, "samples", minimum=2, error=ParameterError) if "energy_drift" in keep else 2
            chunk_points = default_chunk_points(steps, kept, len(arm.joint_names))
        study = cls(
            arm=arm_spec(arm), space=space, t_final=t_final, dt=dt, keep=tuple(keep), method=method,
            samples=samples, q0=_float_tuple(q0, arm.joint_names, "q0"), v0=_float_tuple(v0, arm.joint_names, "v0"),
            chunk=chunk_shape(space.shape, chunk_points), backend=backend, _arm=arm,
        )
        study.validate()
        return study

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Raise :class:`ParameterError` unless the study's keep list and variables fit its arm
        (:class:`StateError` for times that are not numbers > 0 or ask for too many motion-steps)."""
        for name, value in (("t_final", self.t_final), ("dt", self.dt)):
            positive(value, name, "s")  # StateError, as simulate and simulate_batch
        per_chunk = int(np.prod(self.chunk))
        with np.errstate(over="ignore"):
            motion_steps = per_chunk * (self.t_final / self.dt)
        check_work(f"a sweep task (one simulate_batch) of {per_chunk} motions over {self.t_final:g} s; a smaller "
                   "chunk (--chunk) or a longer dt lowers it", name="dt", value=self.dt, estimate=motion_steps,
                   unit="motion-steps", limit=MAX_MOTION_STEPS)
        if self.dt > self.t_final:
            raise ParameterError(
                f"dt = {self.dt} s is longer than t_final = {self.t_final} s", name="dt", value=self.dt
            )
        integer(self.samples, "samples", minimum=2, error=ParameterError)
        check_keep(self.keep)
        self._validate_method()
        steps = round(self.t_final / self.dt)
        if abs(steps * self.dt - self.t_final) > 1e-9 * self.t_final:
            raise ParameterError(
                f"t_final = {self.t_final!r} s is not a whole number of steps dt = {self.dt!r} s "
                f"({self.t_final / self.dt:.9g} steps); choose dt = t_final / N", name="dt", value=self.dt,
            )
        if "energy_drift" in self.keep and steps % (self.samples - 1):
            raise ParameterError(
                f"energy_drift samples = {self.samples}: the {steps} steps must split into {self.samples - 1} "
                "equal intervals; choose samples - 1 dividing the number of steps", name="samples", value=self.samples,
            )
        nv = len(self.arm["damping"])
        planar = "parameters" in self.arm
        if "flip_time" in self.keep and not planar:
            raise ParameterError(
                "flip_time needs the planar two-link arm (SOURCE 'paper[:READING]' or TwoLinkParameters): "
                "for an arm read from a URDF the library does not know which way is up",
                name="keep", value="flip_time",
            )
        for name in self.space.names:
            kind, joint = parse_variable(name)
            if joint is not None and joint >= nv:
                raise ParameterError(f"variable {name}: the arm has {nv} joints, so I must be 1..{nv}", name=name)
            if joint is None and not planar:
                raise ParameterError(
                    f"variable {name}: a parameter of TwoLinkParameters can be swept only on an arm built "
                    "from them (SOURCE 'paper[:READING]'), not on one read from a URDF",
                    name=name,
                )
            if kind in _LOWER_BOUNDS:
                bound, strict = _LOWER_BOUNDS[kind]
                values = _variable_values(self.space, name)
                worst = float(np.min(values))
                if worst < bound or (strict and worst <= bound):
                    relation = ">" if strict else ">="
                    raise ParameterError(
                        f"variable {name}: value {worst!r} out of range; expected {name} {relation} {bound}",
                        name=name, value=worst,
                    )

    def _validate_method(self) -> None:
        """The method must be a fixed-step integrator of simulate_batch, the backend one of
        its backends that can run this arm (checked here, before a store exists)."""
        from ..simulation.batch.backends import BACKENDS
        from ..simulation.batch.integrators import INTEGRATORS

        if self.method not in INTEGRATORS:
            raise ParameterError(f"method {self.method!r} is not a fixed-step method of simulate_batch; expected "
                                 f"one of {', '.join(INTEGRATORS)}", name="method", value=self.method)
        if self.backend not in BACKENDS:
            raise ParameterError(f"backend {self.backend!r} is not a simulate_batch backend; expected one of "
                                 f"{', '.join(BACKENDS)}", name="backend", value=self.backend)
        if self.backend in ("closed-form", "compiled") and "parameters" not in self.arm:
            arm = arm_from_spec(self.arm)
            if not arm.is_planar_two_link:
                raise ParameterError(f"backend {self.backend!r} runs only the planar two-link chain; {arm.source} "
                                     f"takes {arm.fast_path}; use 'pinocchio' or 'auto'",
                                     name="backend", value=self.backend)

    # ------------------------------------------------------------------ identity
    def description(self) -> dict[str, Any]:
        """The JSON description that fixes the results (and nothing else)."""
        return {
            "format": FORMAT,
            "arm": self.arm,
            "space": self.space.to_dict(),
            "t_final": float(self.t_final),
            "dt": float(self.dt),
            "method": self.method,
            "backend": self.backend,
            "samples": int(self.samples),
            "keep": list(self.keep),
            "q0": list(self.q0),
            "v0": list(self.v0),
            "chunk": list(self.chunk),
        }

    @property
    def study_id(self) -> str:
        """SHA-256 of the canonical JSON of :meth:`description` (hex)."""
        if self._id is None:
            text = json.dumps(self.description(), sort_keys=True, separators=(",", ":"))
            object.__setattr__(self, "_id", hashlib.sha256(text.encode("utf-8")).hexdigest())
        return self._id  # type: ignore[return-value]

    @classmethod
    def from_description(cls, data: dict[str, Any]) -> Study:
        """Rebuild and validate a study from :meth:`description`."""
        if data.get("format") != FORMAT:
            raise ParameterError(f"not a study description of format {FORMAT}: {data.get('format')!r}", name="format")
        study = cls(
            arm=data["arm"], space=space_from_dict(data["space"]), t_final=data["t_final"], dt=data["dt"],
            keep=tuple(data["keep"]), method=data["method"], samples=int(data["samples"]),
            q0=tuple(data["q0"]), v0=tuple(data["v0"]), chunk=tuple(data["chunk"]), backend=data["backend"],
        )
        study.validate()
        return study

    # ------------------------------------------------------------------ layout
    @property
    def nv(self) -> int:
        """Number of joints (velocity coordinates) of the arm."""
        return len(self.arm["damping"])

    @property
    def shape(self) -> tuple[int, ...]:
        """The point set's shape: the leading axes of every stored array."""
        return self.space.shape

    @property
    def chunk_counts(self) -> tuple[int, ...]:
        """Number of chunks (tasks) along each axis."""
        return chunk_grid(self.shape, self.chunk)

    @property
    def n_chunks(self) -> int:
        """Number of chunks (tasks) in all."""
        return int(np.prod(self.chunk_counts, dtype=np.int64))

    def chunk_indices(self) -> list[tuple[int, ...]]:
        """Every chunk's index in the chunk grid, in C order."""
        return [tuple(int(i) for i in ix) for ix in np.ndindex(*self.chunk_counts)]

    def region(self, index: Sequence[int]) -> Region:
        """The slices of the points of chunk ``index``."""
        return chunk_region(index, self.shape, self.chunk)

    @property
    def steps(self) -> int:
        """Integration steps per motion (t_final / dt rounded to the nearest integer)."""
        return max(1, round(self.t_final / self.dt))

    # ------------------------------------------------------------------ points
    def base_arm(self) -> Arm:
        """The arm before any swept arm variable is applied (built once, then cached)."""
        if self._arm is None:
            object.__setattr__(self, "_arm", arm_from_spec(self.arm))
        return self._arm  # type: ignore[return-value]

    def initial_states(self, values: dict[str, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, v0)``, each ``(n, nv)``: the base state with the swept qI, vI put in."""
        q0 = np.tile(np.asarray(self.q0, dtype=float), (n, 1))
        v0 = np.tile(np.asarray(self.v0, dtype=float), (n, 1))
        for name, column in values.items():
            kind, joint = parse_variable(name)
            if kind == "q":
                q0[:, joint] = column
            elif kind == "v":
                v0[:, joint] = column
        return q0, v0

    def arm_groups(self, values: dict[str, np.ndarray], n: int) -> list[tuple[Arm, np.ndarray]]:
        """The points grouped by arm: ``[(arm, rows), ...]`` with ``rows`` indices into
        the ``n`` points; one group of every row when no arm variable is swept."""
        names = [name for name in values if parse_variable(name)[0] in ARM_KINDS]
        if not names:
            return [(self.base_arm(), np.arange(n))]
        table = np.stack([values[name] for name in names], axis=1)
        keys, inverse = np.unique(table, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        return [(self._arm_for(names, key), np.flatnonzero(inverse == g)) for g, key in enumerate(keys)]

    def _arm_for(self, names: list[str], key: np.ndarray) -> Arm:
        cache_key = (self.study_id, tuple(names), tuple(float(x) for x in key))
        arm = _ARM_CACHE.get(cache_key)
        if arm is not None:
            _ARM_CACHE.move_to_end(cache_key)
            return arm
        springs = [list(s) for s in self.arm["springs"]]
        damping = list(self.arm["damping"])
        params = dict(self.arm.get("parameters") or {})
        for name, value in zip(names, key):
            kind, joint = parse_variable(name)
            if joint is None:  # a parameter of TwoLinkParameters; kI, q0I and dI carry a joint
                params[kind] = float(value)
            elif kind == "k":
                springs[joint][0] = float(value)
            elif kind == "q0":
                springs[joint][1] = float(value)
            else:  # "d": names holds only ARM_KINDS
                damping[joint] = float(value)
        if params != (self.arm.get("parameters") or {}):
            arm = arm_from_spec({**self.arm, "parameters": params, "springs": springs, "damping": damping})
        else:
            arm = self.base_arm().replace(springs=[Spring(k, q) for k, q in springs], damping=damping)
        _ARM_CACHE[cache_key] = arm
        while len(_ARM_CACHE) > _ARM_CACHE_SIZE:
            _ARM_CACHE.popitem(last=False)
        return arm


_ARM_CACHE: OrderedDict[tuple, Arm] = OrderedDict()
_ARM_CACHE_SIZE = 256


def grid_study(arm: Arm, axes: Sequence[str], **kwargs: Any) -> Study:
    """Shorthand: a :class:`Study` over the grid of ``axes`` (``"q1=-3.14:3.14:512"`` ...)."""
    from .grid import parse_axis

    limit = kwargs.get("max_points", MAX_POINTS)
    return Study.create(arm, Grid(tuple(parse_axis(a, max_points=limit) for a in axes)), **kwargs)
