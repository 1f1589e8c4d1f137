"""springnet: mass-spring networks from Python, on the same core as the ``springnet`` CLI.

A network is nodes (``(n, D)`` positions, D = 2 or 3, in m) joined by springs
(``i j k``, stiffness k in N, optional rest length l in m), some nodes fixed, masses
(kg) and gravity (m/s², default ``[0, -9.81]`` or ``[0, 0, -9.81]``). A spring's energy
is ``E = ½ k l ε²`` with ``ε = |xi − xj| / l − 1``. DOFs are ``[x0, y0, x1, y1, …]``;
nodes are 0-based.

>>> import numpy as np, springnet as sn
>>> net = sn.Network(positions=np.array([[0.0, 0.0], [0.0, -1.0]]),
...                  springs=np.array([[0, 1, 100.0]]), fixed=[0])
>>> sim = sn.Simulation(net, method="newmark", dt=0.01)
>>> res = sim.run(t_end=1.0)
>>> res.x.shape
(101, 2, 2)

Every keyword of :class:`Simulation` (and of :func:`run`) is a key of the CLI's
scenario file, handed to it unchanged: ``tolerance=1e-8`` is ``[integrator]
tolerance``, ``every=10`` is ``[output] every``, and any other keyword is a top-level
key (``allow_duplicate_springs=True``, or the tables the CLI reads such as
``load=[{...}]``). A key the CLI does not know raises :class:`InputError` listing
the valid ones, exactly as a scenario file would.

Warnings: what the CLI prints as ``warning: …`` (a node with no spring, a part no fixed
node holds, duplicate springs where allowed) is a :class:`SpringnetWarning`, raised when
a run or a solve is set up (:class:`Simulation`, :func:`run`, :func:`equilibrium`,
:func:`run_scenario`: about the network with all its settings, as ``springnet run``
prints them), listed in ``Network.warnings`` (the network alone) and
``Result.summary["warnings"]`` (as in ``summary.json``).

Errors: :class:`InputError` (a :class:`ValueError`) carries the CLI's ``file:line``
message; :class:`SolverError` (a :class:`RuntimeError`) carries ``step``, ``time``,
``residual_history`` and ``likely_cause``, and ``result`` with the frames computed
before the failure. Long calls release the GIL and check for Ctrl-C every 50 ms; a
``KeyboardInterrupt`` leaves a :class:`Simulation` at its last completed step.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
import warnings as _warnings
from typing import Any, Dict, Iterable, Optional

import numpy as np

from . import _springnet as _native
from ._springnet import InputError, SolverError

__all__ = [
    "InputError",
    "SolverError",
    "SpringnetWarning",
    "Network",
    "Simulation",
    "Result",
    "run",
    "run_scenario",
    "equilibrium",
    "info",
    "spring_gradient",
    "spring_hessian",
]
__version__ = _native.__version__

#: The keys of the scenario's ``[integrator]`` and ``[output]`` tables, from the core's
#: own schema: each is also a flat keyword of :class:`Simulation`.
_TABLE_KEYS: Dict[str, list] = _native.table_keys()


class SpringnetWarning(UserWarning):
    """What the CLI prints as ``warning: …``: accepted, but probably not meant (a node
    with no spring, a part that no fixed node holds, duplicate springs where allowed).
    The core groups them as the CLI does: one warning per kind, its first few nodes and
    then a count (``and 12 more``)."""


def _warn(messages: Iterable[str]) -> None:
    """Raises each message as a :class:`SpringnetWarning`, located at the caller's line."""
    for message in messages:
        _warnings.warn(message, SpringnetWarning, stacklevel=3)


def _plain(value: Any) -> Any:
    """A JSON-ready value: NumPy scalars and arrays, paths and tuples made plain."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def _keyword(path: list) -> str:
    """The keyword of a scenario entry: ``time.dt`` is ``dt``, ``integrator.beta`` is
    ``beta``, ``obstacle[0].normal`` stays as it is."""
    key = ""
    for name in path:
        key += f"[{name}]" if isinstance(name, int) else (f".{name}" if key else name)
    if key in ("time.dt", "time.end"):
        return "dt" if key == "time.dt" else "t_end"
    for table in ("integrator.", "output."):
        if key.startswith(table):
            return key[len(table):]
    return key


def _finite(value: Any, path: list) -> None:
    """Refuses a NaN or infinite number anywhere in the settings, naming its keyword."""
    if isinstance(value, dict):
        for k, v in value.items():
            _finite(v, path + [k])
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _finite(v, path + [i])
    elif isinstance(value, float) and not np.isfinite(value):
        raise InputError(f"keyword `{_keyword(path)}`: {value} is not a finite number; give a finite value")


def _json(scenario: Dict[str, Any]) -> str:
    plain = _plain(scenario)
    _finite(plain, [])
    return json.dumps(plain, allow_nan=False)


def _count(value: Any, name: str, least: int) -> int:
    """A whole number ≥ ``least`` for the argument ``name`` (no silent truncation of
    ``2.5``, no bare OverflowError for ``-1``)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} = {value!r}: give a whole number ≥ {least} (an int)")
    if value < least:
        raise InputError(f"{name} = {value}: give a whole number ≥ {least}")
    return int(value)


def _nodes(fixed: Any) -> list:
    """The ``fixed`` keyword as a list of node indices."""
    if isinstance(fixed, (str, bytes, dict)) or not isinstance(fixed, Iterable):
        raise InputError(f"fixed = {fixed!r}: give the fixed nodes as a list of 0-based node indices, e.g. fixed=[0, 3]")
    nodes = []
    for node in np.asarray(list(fixed), dtype=object).reshape(-1).tolist():
        whole = isinstance(node, (int, np.integer)) and not isinstance(node, bool)
        if not whole and isinstance(node, float) and node.is_integer():
            whole, node = True, int(node)
        if not whole:
            raise InputError(f"fixed: {node!r} is not a node index; give 0-based node indices (whole numbers ≥ 0), e.g. fixed=[0, 3]")
        nodes.append(int(node))
    return nodes


class Network:
    """A spring network: nodes, springs, fixed nodes, masses and gravity.

    ``Network(positions, springs, fixed=[], mass=1.0, masses=None, gravity=None)``
    builds one from arrays: ``positions`` ``(n, D)`` float64 (m), ``springs`` ``(m, 3)``
    rows ``i, j, k`` (0-based nodes, stiffness in N) or ``(m, 4)`` with the rest length
    (m) last, ``masses`` ``(n,)`` (kg) instead of one ``mass``. ``gravity=None`` is the
    CLI's default. Extra keywords are top-level scenario keys
    (``allow_duplicate_springs=True``).

    The arrays are written once (exactly, 17 significant digits) to a private temporary
    folder that the CLI's readers read, so a network from arrays is checked, numbered
    and run exactly as one from files; an error names the array row (``springs
    array:4`` is row 3).
    """

    def __init__(
        self,
        positions: Any,
        springs: Any,
        fixed: Iterable[int] = (),
        mass: Optional[float] = None,
        masses: Any = None,
        gravity: Optional[Iterable[float]] = None,
        **scenario: Any,
    ) -> None:
        positions = np.ascontiguousarray(positions, dtype=np.float64)
        if positions.ndim != 2 or positions.shape[1] not in (2, 3):
            raise InputError(
                f"positions: shape {positions.shape}; give an (n, 2) or (n, 3) array of "
                "node coordinates (m)"
            )
        springs = np.asarray(springs, dtype=np.float64)
        if springs.ndim != 2 or springs.shape[1] not in (3, 4):
            raise InputError(
                f"springs: shape {springs.shape}; give an (m, 3) array of rows i, j, k "
                "(0-based nodes, stiffness in N), or (m, 4) with the rest length (m) last"
            )
        ends = springs[:, :2]
        if ends.size and not (np.all(ends == np.round(ends)) and np.all(ends >= 0)):
            row = int(np.argmax(np.any((ends != np.round(ends)) | (ends < 0), axis=1)))
            raise InputError(
                f"springs row {row}: nodes {ends[row].tolist()}; the first two columns "
                "are 0-based node indices (whole numbers ≥ 0)"
            )
        self._folder = tempfile.TemporaryDirectory(prefix="springnet-")
        folder = pathlib.Path(self._folder.name)
        nodes_path, springs_path = folder / "nodes.txt", folder / "springs.txt"
        np.savetxt(nodes_path, positions, fmt="%.17g")
        spring_format = "%d %d %.17g" + (" %.17g" if springs.shape[1] == 4 else "")
        np.savetxt(springs_path, springs, fmt=spring_format)
        masses_path = None
        if masses is not None:
            masses_path = folder / "masses.txt"
            np.savetxt(masses_path, np.asarray(masses, dtype=np.float64).reshape(-1), fmt="%.17g")
        self._renames = {
            str(nodes_path): "positions array",
            str(springs_path): "springs array",
            str(masses_path): "masses array",
        }
        self._setup(nodes_path, springs_path, fixed, mass, masses_path, gravity, scenario)

    @classmethod
    def from_files(
        cls,
        nodes: "os.PathLike[str] | str",
        springs: "os.PathLike[str] | str",
        fixed: Iterable[int] = (),
        mass: Optional[float] = None,
        masses: "os.PathLike[str] | str | None" = None,
        gravity: Optional[Iterable[float]] = None,
        **scenario: Any,
    ) -> "Network":
        """A network from the CLI's files: ``nodes`` (``x y`` or ``x y z`` per line),
        ``springs`` (``i j k`` or ``i j k l`` per line), optionally ``masses`` (one per
        line). Bad input raises :class:`InputError` with the file and line."""
        net = cls.__new__(cls)
        net._folder = None
        net._renames = {}
        absolute = lambda p: None if p is None else os.path.abspath(os.fspath(p))  # noqa: E731
        net._setup(absolute(nodes), absolute(springs), fixed, mass, absolute(masses), gravity, scenario)
        return net

    def _setup(self, nodes, springs, fixed, mass, masses, gravity, scenario) -> None:
        settings: Dict[str, Any] = {"nodes": nodes, "springs": springs, "fixed": _nodes(fixed)}
        if mass is not None:
            settings["mass"] = mass
        if masses is not None:
            settings["masses"] = masses
        if gravity is not None:
            # The core checks the entries (a wrong one is an error at keyword `gravity`).
            settings["gravity"] = list(gravity) if isinstance(gravity, Iterable) and not isinstance(gravity, str) else gravity
        settings.update(scenario)
        self._settings = settings
        loaded = self._call(_native.load_network, self.scenario(method="static"))
        self._positions = loaded["positions"]
        self._positions.setflags(write=False)
        self._masses = loaded["masses"]
        self._masses.setflags(write=False)
        self.dim: int = loaded["dim"]
        self.spring_count: int = loaded["springs"]
        self.free_dofs: int = loaded["free_dofs"]
        self.warnings: list = [self._rename(w) for w in loaded["warnings"]]

    def _call(self, function, scenario: Dict[str, Any]):
        """Calls the core; an error about a temporary file names the array instead."""
        try:
            return function(_json(scenario))
        except InputError as error:
            raise InputError(self._rename(str(error))) from None

    def _rename(self, message: str) -> str:
        """``message`` with the temporary files of a network from arrays named as the
        arrays (``positions array:3`` is row 2)."""
        for path, name in self._renames.items():
            message = message.replace(path, name)
        return message

    def scenario(self, **settings: Any) -> Dict[str, Any]:
        """The scenario (as the CLI's TOML, in a dict) of this network with ``settings``
        (the keywords of :class:`Simulation`)."""
        top: Dict[str, Any] = {"name": "python", **self._settings}
        tables: Dict[str, Dict[str, Any]] = {"integrator": {}, "output": {}, "time": {}}
        for key, value in settings.items():
            if key in tables and isinstance(value, dict):
                tables[key].update(value)
            elif key == "dt":
                tables["time"]["dt"] = value
            elif key == "t_end":
                tables["time"]["end"] = value
            elif key in _TABLE_KEYS["integrator"]:
                tables["integrator"][key] = value
            elif key in _TABLE_KEYS["output"]:
                tables["output"][key] = value
            else:
                top[key] = value
        for name, table in tables.items():
            if table:
                top[name] = table
        return top

    @property
    def positions(self) -> np.ndarray:
        """Initial positions ``(n, D)`` (m), read-only."""
        return self._positions

    @property
    def masses(self) -> np.ndarray:
        """Node masses ``(n,)`` (kg), read-only."""
        return self._masses

    @property
    def node_count(self) -> int:
        """Number of nodes."""
        return self._positions.shape[0]

    @property
    def fixed(self) -> list:
        """The fixed nodes (0-based)."""
        return list(self._settings["fixed"])

    def __repr__(self) -> str:
        return (
            f"Network({self.dim}D, {self.node_count} nodes, {self.spring_count} springs, "
            f"{len(self.fixed)} fixed, {self.free_dofs} free DOFs)"
        )


def _broken(summary: Dict[str, Any]) -> Dict[str, np.ndarray]:
    """``broken.csv``'s columns from ``summary.json``'s ``broken`` (``{}`` without it)."""
    breaks = summary.get("broken")
    if breaks is None:
        return {}
    return {
        "spring": np.array([b["spring"] for b in breaks], dtype=np.int64),
        "t": np.array([b["t"] for b in breaks], dtype=np.float64),
        "strain": np.array([b["strain"] for b in breaks], dtype=np.float64),
    }


class Result:
    """The frames a run kept and its summary: what the CLI's files hold.

    ``t`` ``(F,)`` times (s); ``x``, ``v`` ``(F, n, D)`` positions (m) and velocities
    (m/s); ``summary`` the dict of the CLI's ``summary.json``. The tables are dicts of
    ``(F,)`` arrays, one per frame, keyed by the CLI's column names (whatever columns
    the CLI writes, so a column it adds appears here with no change):

    - ``energy``: ``energy.csv`` (J): ``kinetic``, ``elastic``, ``gravity``, ``total``,
      then ``dissipated`` (damping), ``external`` and ``supports`` (loads, motions),
      ``actuation`` (actuators), ``fracture`` (``break_strain``), ``contact`` (barrier
      energy) and ``friction`` (work friction took out) with obstacles, as the scenario
      has them;
    - ``reactions``: ``reactions.csv`` (N), the reaction at each prescribed DOF
      (``rx0``, ``ry0``, … for node 0), with ``load`` or ``motion``; else ``{}``;
    - ``contacts``: ``contacts.csv``, per obstacle ``k``: ``activek`` (nodes in
      contact), ``normalk`` and ``frictionk`` (total forces, N), with ``obstacle``;
      else ``{}``;
    - ``broken``: ``broken.csv``, one entry per broken spring in time order:
      ``spring`` (0-based), ``t`` (s), ``strain``, with ``break_strain``; else ``{}``.

    The frame arrays are the core's buffers, handed over without a copy.
    """

    def __init__(self, t, x, v, energy, summary, reactions=None, contacts=None) -> None:
        self.t: np.ndarray = t
        self.x: np.ndarray = x
        self.v: np.ndarray = v
        self.energy: Dict[str, np.ndarray] = energy
        self.summary: Dict[str, Any] = summary
        self.reactions: Dict[str, np.ndarray] = {} if reactions is None else reactions
        self.contacts: Dict[str, np.ndarray] = {} if contacts is None else contacts
        self.broken: Dict[str, np.ndarray] = _broken(summary)

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        status = self.summary.get("status", "?")
        return f"Result({len(self.t)} frames, t = {self.t[0] if len(self.t) else 0} … {self.t[-1] if len(self.t) else 0} s, {status})"


class Simulation:
    """A network, an integrator and the state, stepped by the caller.

    ``Simulation(net, method="implicit-euler", dt=0.01, **settings)``: ``method`` is one
    of ``implicit-euler``, ``newmark``, ``forward-euler``, ``symplectic-euler``,
    ``verlet``; ``settings`` are the CLI's scenario keys as keywords: ``tolerance``,
    ``max_iterations``, ``beta``, ``gamma``, ``damping``, ``max_halvings``,
    ``reuse_factorization``, ``linear_solver`` (``[integrator]``), ``every``, ``energy``
    (``[output]``), and any top-level key. Each step goes through the CLI's time loop
    (step halving, divergence checks), so :meth:`run` from ``t = 0`` equals
    ``springnet run`` bit for bit. Times are ``k·dt``.

    ``x`` and ``v`` return ``(n, D)`` copies of the state (one copy each); setting them
    copies the given array into the state once (no copy when it is already a
    C-contiguous float64 array of that shape). :meth:`step` moves no array at all.
    """

    def __init__(
        self,
        net: Network,
        method: str = "implicit-euler",
        dt: Optional[float] = None,
        **settings: Any,
    ) -> None:
        if dt is None:
            raise InputError(
                "dt: the time step (s) is required; sn.info(net)['dt_suggested'] is T_min/20, "
                "and explicit methods need dt below sn.info(net)['dt_crit']"
            )
        if method == "static":
            raise InputError(
                "method='static' is not a time integrator: sn.equilibrium(net, …) solves "
                "the static equilibrium as `springnet run --method static` does"
            )
        self.network = net
        settings.setdefault("t_end", 0.0)
        scenario = net.scenario(method=method, dt=dt, **settings)
        self._every = _count(scenario.get("output", {}).get("every", 1), "every", 1)
        self._native = net._call(_native.NativeSession, scenario)
        _warn(self.warnings)

    @classmethod
    def _wrap(cls, native, every: int, net: Optional[Network] = None) -> "Simulation":
        sim = cls.__new__(cls)
        sim.network = net
        sim._native = native
        sim._every = every
        return sim

    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps of ``dt``. Raises :class:`SolverError` if a step fails
        (also halved); the state is then at the last completed step."""
        self._native.step(_count(n, "step: n", 0))

    def run(self, t_end: float, every: Optional[int] = None) -> Result:
        """Runs from the current ``t`` to ``t_end`` (s), keeping every ``every``-th step
        of the grid (counted from ``t = 0``, as the CLI does; default the ``every``
        setting, 1) and the last one, with the current state as the first frame.

        On a failing step or a divergence raises :class:`SolverError`, on Ctrl-C
        ``KeyboardInterrupt``; either has ``.result``, the frames up to the last
        completed step, where the simulation stays."""
        t, x, v, tables, summary, error = self._native.run(
            float(t_end), _count(self._every if every is None else every, "every", 1)
        )
        summary = json.loads(summary)
        summary["warnings"] = self.warnings
        result = Result(t, x, v, tables["energy"], summary, tables["reactions"], tables["contacts"])
        if error is not None:
            error.result = result
            raise error
        return result

    @property
    def t(self) -> float:
        """Time (s). Setting it needs a step of the grid, ``k·dt``."""
        return self._native.t

    @t.setter
    def t(self, value: float) -> None:
        self._native.set_time(float(value))

    @property
    def dt(self) -> float:
        """The time step (s)."""
        return self._native.dt

    @property
    def steps(self) -> int:
        """The step the state is at (``t = steps·dt``)."""
        return self._native.step_index

    @property
    def x(self) -> np.ndarray:
        """Positions ``(n, D)`` (m): a copy."""
        return self._native.positions()

    @x.setter
    def x(self, value: Any) -> None:
        self._native.set_positions(self._flat(value, "x"))

    @property
    def v(self) -> np.ndarray:
        """Velocities ``(n, D)`` (m/s): a copy."""
        return self._native.velocities()

    @v.setter
    def v(self, value: Any) -> None:
        self._native.set_velocities(self._flat(value, "v"))

    @property
    def warnings(self) -> list:
        """The warnings about the network with these settings, as ``springnet run``
        prints them (raised as :class:`SpringnetWarning` when the simulation was made)."""
        rename = self.network._rename if self.network is not None else (lambda w: w)
        return [rename(w) for w in self._native.warnings]

    def _flat(self, value: Any, name: str) -> np.ndarray:
        array = np.ascontiguousarray(value, dtype=np.float64)
        dim = self._native.dim
        if array.ndim != 2 or array.shape[1] != dim:
            raise ValueError(f"{name}: shape {array.shape}; give an (n, {dim}) array, one row per node")
        return array.reshape(-1)


def run(
    nodes: "os.PathLike[str] | str | None" = None,
    springs: "os.PathLike[str] | str | None" = None,
    *,
    network: Optional[Network] = None,
    fixed: Iterable[int] = (),
    mass: Optional[float] = None,
    masses: "os.PathLike[str] | str | None" = None,
    gravity: Optional[Iterable[float]] = None,
    dt: float,
    t_end: float,
    method: str = "implicit-euler",
    every: int = 1,
    **settings: Any,
) -> Result:
    """``springnet run`` without files out: a network (from ``nodes``/``springs`` files,
    or ``network=``) run from ``t = 0`` to ``t_end`` with ``method`` and ``dt``; the
    other keywords as :class:`Simulation`'s."""
    if network is None:
        if nodes is None or springs is None:
            raise InputError("give nodes= and springs= (files), or network=")
        network = Network.from_files(nodes, springs, fixed=fixed, mass=mass, masses=masses, gravity=gravity)
    sim = Simulation(network, method=method, dt=dt, every=every, **settings)
    return sim.run(t_end, every)


def _read_table(folder: pathlib.Path, stem: str):
    csv, npy = folder / f"{stem}.csv", folder / f"{stem}.npy"
    if csv.exists():
        header = csv.read_text().split("\n", 1)[0].split(",")
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
        return header, data
    if npy.exists():
        data = np.load(npy)
        return None, data.reshape(data.shape[0], -1)
    return None, None


def run_scenario(
    path: "os.PathLike[str] | str",
    out: "os.PathLike[str] | str | None" = None,
    force: bool = False,
) -> Result:
    """Runs a scenario file as ``springnet run`` does.

    ``out=None`` keeps everything in memory; ``out="dir"`` also writes the CLI's files
    there (trajectory, velocity, energy, summary, plots as the scenario asks) and reads
    the frames back (exactly: the CLI writes floats that round-trip). ``force``
    overwrites a folder holding another scenario's results. A ``static`` scenario needs
    ``out`` (or use :func:`equilibrium`)."""
    if out is None:
        native, t_end, every = _native.NativeSession.from_file(os.fspath(path))
        _warn(native.warnings)
        return Simulation._wrap(native, every).run(t_end, every)
    summary = json.loads(_native.run_scenario_into(os.fspath(path), os.fspath(out), force))
    _warn(summary.get("warnings", []))
    folder = pathlib.Path(out)
    dim = summary["dim"]
    _, trajectory = _read_table(folder, "trajectory")
    _, velocity = _read_table(folder, "velocity")
    if trajectory is None:
        final = np.asarray(summary["final"]["positions"], dtype=np.float64)
        t = np.array([summary["final"]["t"]])
        x = final[None, :, :]
        v = np.asarray(summary["final"]["velocities"], dtype=np.float64)[None, :, :]
    else:
        t = trajectory[:, 0].copy()
        x = trajectory[:, 1:].reshape(len(t), -1, dim)
        v = velocity[:, 1:].reshape(len(t), -1, dim)
    tables = {}
    for stem in ("energy", "reactions", "contacts"):
        header, table = _read_table(folder, stem)
        tables[stem] = {}
        if header is not None and table is not None:
            tables[stem] = {name: table[:, k].copy() for k, name in enumerate(header) if k > 0}
    result = Result(t, x, v, tables["energy"], summary, tables["reactions"], tables["contacts"])
    if summary.get("status") == "failed":
        error = SolverError(summary.get("error", "the run failed"))
        error.result = result
        raise error
    return result


def equilibrium(net: Network, full: bool = False, **settings: Any) -> Any:
    """The static equilibrium ``(n, D)`` (m) from the initial positions, as
    ``springnet run --method static`` finds it, by the same code: the full loads, each
    motion's last table row, the obstacles' barrier (no friction), and with
    ``break_strain`` the springs strained past it broken and the equilibrium found again
    until none breaks. ``settings`` are scenario keys (``tolerance``, ``load=[…]``,
    ``obstacle=[…]``, ``break_strain``, …).

    ``full=True`` returns a dict instead: ``positions`` and ``summary.json``'s
    ``equilibrium`` figures (``residual_norm``, ``iterations``, ``potential_energy``),
    ``reactions`` (its ``reactions``, or None) and ``broken`` (as
    :attr:`Result.broken`). A failing solve raises :class:`SolverError` with its
    likely cause."""
    scenario = net.scenario(method="static", **settings)
    positions, details = net._call(_native.equilibrium, scenario)
    details = json.loads(details)
    _warn([net._rename(w) for w in details.pop("warnings")])
    if not full:
        return positions
    details["positions"] = positions
    details["broken"] = _broken(details)
    return details


def info(net: Network) -> Dict[str, Any]:
    """``springnet info --json`` of the network: ``omega_min``, ``omega_max``,
    ``dt_crit``, ``dt_safe``, ``dt_suggested``, ``warnings``, …"""
    return json.loads(net._call(_native.info, net.scenario(method="static")))


def spring_gradient(xi: Any, xj: Any, l: float, k: float) -> np.ndarray:
    """The seed's ``gradEs``: ``[∂E/∂xi, ∂E/∂xj]`` ``(2D,)`` (N) of one spring of rest
    length ``l`` (m) and stiffness ``k`` (N), ``E = ½ k l ε²``."""
    return _native.spring_gradient(_point(xi), _point(xj), float(l), float(k))


def spring_hessian(xi: Any, xj: Any, l: float, k: float) -> np.ndarray:
    """The seed's ``hessEs``: the exact ``(2D, 2D)`` Hessian (N/m) of one spring."""
    return _native.spring_hessian(_point(xi), _point(xj), float(l), float(k))


def _point(x: Any) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
