"""The massive tether at rest and about rest: its static shape under the gravity gradient and
drag, and the linear modes about it (docs/model.md, The massive tether).

The shape is the state of the N-node model (tethersat.model.kernel) whose accelerations vanish
at rest on the circular orbit at t = 0 (the orbiter at the origin, as the paper's equilibrium),
solved by Newton's method on the 3N node positions. The modes are the eigenvalues of the
kernel's own right-hand side linearised there (central differences, 6N x 6N), each pair named
by its shape: pitch and roll (the lowest in-plane and out-of-plane pairs across the chord),
elastic (along the chord), then the string modes in and out of the plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SimulationError
from ..integrate import backend
from ..model import kernel
from ..model.frame import altitude_m
from ..model.kernel import Coefficients
from ..model.params import ParamBatch, SystemParams
from .stability import Equilibria, equilibrium

SHAPE_TOLERANCE = 1e-13  # Newton stops when a step moves no node by more than this [-]
MAX_NEWTON = 60
FD_POSITION = 1e-7  # the central differences' step on the state [-]: ~1e-8 relative errors


@dataclass(frozen=True)
class Shape:
    """The tether's static shape [-] (lengths in l_u) and its SI face."""

    params: SystemParams
    """The parameter point (at e = 0, i = 0 the shape's own orbit)."""
    nodes: np.ndarray
    """(N + 1, 3): the orbiter (0, 0, 0), the interior nodes, the subsatellite [-]."""
    state: np.ndarray
    """The kernel's state of the shape at rest (6 N) [-]: the subsatellite, then the nodes."""

    @property
    def tension_N(self) -> np.ndarray:
        """The tension of each segment, from the orbiter down (N,) [N]."""
        seg = _lengths(self.nodes) * self.params.segments
        return self.params.ea_N * np.maximum(seg - 1.0, 0.0)

    @property
    def pitch_top_rad(self) -> float:
        """The in-plane angle of the highest segment from the local vertical [rad]."""
        d = self.nodes[1] - self.nodes[0]
        return math.atan2(d[1], d[0])

    @property
    def pitch_bottom_rad(self) -> float:
        """The in-plane angle of the lowest segment from the local vertical [rad]."""
        d = self.nodes[-1] - self.nodes[-2]
        return math.atan2(d[1], d[0])

    @property
    def pitch_rad(self) -> float:
        """The chord's pitch [rad], seen from the orbiter."""
        return math.atan2(self.nodes[-1, 1], self.nodes[-1, 0])

    @property
    def max_deflection_m(self) -> float:
        """The largest distance of a node from the chord [m]."""
        c = self.nodes[-1] / np.linalg.norm(self.nodes[-1])
        return float(np.linalg.norm(np.cross(self.nodes, c), axis=1).max()) * self.params.length_m

    @property
    def altitude_m(self) -> float:
        """The subsatellite's altitude [m]."""
        p = self.params
        return float(altitude_m(p.orbit_radius_m, self.nodes[-1, 0], p.length_m))

    def as_dict(self) -> dict:
        """The shape as JSON-ready numbers, units in the keys."""
        L = self.params.length_m
        return {
            "x_m": float(self.nodes[-1, 0] * L),
            "y_m": float(self.nodes[-1, 1] * L),
            "pitch_rad": self.pitch_rad,
            "pitch_top_rad": self.pitch_top_rad,
            "pitch_bottom_rad": self.pitch_bottom_rad,
            "tension_N": float(self.tension_N[-1]),
            "tension_orbiter_N": float(self.tension_N[0]),
            "max_deflection_m": self.max_deflection_m,
            "altitude_m": self.altitude_m,
        }


def _circular(p: SystemParams) -> SystemParams:
    """p on the circular equatorial orbit, where the shape and the modes are taken."""
    if p.eccentricity or p.inclination_rad:
        return p.with_(eccentricity=0.0, inclination_rad=0.0)
    return p


class _Rhs:
    """The kernel's right-hand side of one point at t = 0 (the functions of the backend)."""

    def __init__(self, p: SystemParams, atmosphere, clipped: bool):
        if not kernel.supports(atmosphere) and hasattr(atmosphere, "tabulated"):
            # NRLMSIS at one place: its spline, as Floquet takes it (the model's own ~1e-6
            # noise on rho would swamp the central differences)
            atmosphere = atmosphere.tabulated()
        self.k = kernel.coefficients(Coefficients.of(p))
        kind, air, coef = kernel.atmosphere_form(atmosphere, p.aero)
        if clipped and kind in (kernel.TABLE, kernel.EXPONENTIAL):
            kind += kernel.CLIPPED  # Newton's probes outside the model held at its ends
        self.form = (kind, air, coef)
        self.f = backend.functions(atmosphere if p.aero else None).derivatives_point
        self.n = 6 * p.segments

    def __call__(self, s: np.ndarray) -> np.ndarray:
        ds = np.zeros(self.n)
        if not self.f(0.0, s, ds, self.k, *self.form, 1.0):
            raise SimulationError("the tether left the atmosphere model's range at rest")
        return ds

    def jacobian(self, s: np.ndarray, columns) -> np.ndarray:
        """d(rhs)/d(s[columns]) by central differences, the step short enough that no
        segment goes slack in them (a stiff tether's strain is small: the kink of max(eps, 0)
        would spoil the difference)."""
        n = self.n // 6
        strain = _lengths(_chain(s)) * n - 1.0
        h = min(FD_POSITION, 0.1 * float(strain.min()) / n) if strain.min() > 0 else FD_POSITION
        J = np.empty((self.n, len(columns)))
        for j, c in enumerate(columns):
            a, b = s.copy(), s.copy()
            a[c] += h
            b[c] -= h
            J[:, j] = (self(a) - self(b)) / (2.0 * h)
        return J


def _chain(s: np.ndarray, orbiter=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The nodes of a state from the orbiter (at rest on the circular orbit: the origin) down
    (N + 1, 3) [-]: the kernel's state holds the subsatellite first."""
    return np.vstack([np.asarray(orbiter, dtype=float), s[6:].reshape(-1, 6)[:, :3], s[:3]])


def node_axes(nodes: np.ndarray):
    """Each node's own directions, in the state's order of the nodes (the subsatellite first):
    along the tether there (the chord of its two neighbours; the lowest segment at the
    subsatellite), across it in the orbit plane, and out of the plane; each (N, 3) unit rows.

    Args:
        nodes: the chain from the orbiter down (N + 1, 3) [-].

    Returns:
        tuple: (along, across, out).
    """
    d = np.vstack([nodes[-1] - nodes[-2], nodes[2:] - nodes[:-2]])
    # row by row, as the paper's tether's single row always was (the same bits)
    along = np.array([r / np.linalg.norm(r) for r in d])
    across = np.array([np.array([-r[1], r[0], 0.0]) / math.hypot(r[0], r[1]) for r in d])
    return along, across, np.cross(along, across)


# a mode pair's kind from the direction its nodes move in and its rank there (the slowest 0)
MODE_KIND = {
    "across": lambda r: "pitch" if r == 0 else f"string-inplane-{r}",
    "out": lambda r: "roll" if r == 0 else f"string-outofplane-{r}",
    "along": lambda r: "elastic" if r == 0 else f"elastic-{r + 1}",
}
DIRECTIONS = ("along", "across", "out")  # node_axes' order


def direction(axes, positions: np.ndarray) -> tuple[str, np.ndarray]:
    """The direction (DIRECTIONS) in which a mode's nodes move most, and their motion in it.

    Args:
        axes: node_axes' (along, across, out), (N, 3) each.
        positions: the mode's position entries node by node (N, 3), complex.

    Returns:
        tuple: (the direction, each node's complex component along it (N,)).
    """
    parts = [np.sum(positions * a, axis=1) for a in axes]
    k = int(np.argmax([np.sum(np.abs(c) ** 2) for c in parts]))
    return DIRECTIONS[k], parts[k]


def _lengths(nodes: np.ndarray) -> np.ndarray:
    """The stretched length of each segment of a chain of nodes (N,) [-]."""
    return np.linalg.norm(np.diff(nodes, axis=0), axis=1)


def _positions(n: int) -> np.ndarray:
    """The state's position entries, node by node (x, y, z of each)."""
    return np.array([6 * j + c for j in range(n) for c in range(3)])


def static_shape(p: SystemParams, atmosphere) -> Shape:
    """The static shape of p's tether on the circular orbit (its e and i are not used).

    Args:
        p: the parameter point.
        atmosphere: the density model.

    Returns:
        Shape: the node positions, the tension along the tether, the angles at both ends.

    Raises:
        SimulationError: Newton does not converge (drag beyond the gravity gradient: no shape).
    """
    p = _circular(p)
    n = p.segments
    # the paper's tether: its equilibrium of Eq. (1) (the bisection, to the last bit); else
    # the first guess: the nodes on the chord of that massless equilibrium
    massless = p.with_(segments=1, tether_density_kg_m=0.0, tether_diameter_m=0.0)
    eq = equilibrium(massless, atmosphere)
    chord = np.array([eq.x, eq.y, eq.z])
    if p.paper_tether:
        return Shape(p, np.vstack([np.zeros(3), chord]), np.array([*chord, 0.0, 0.0, 0.0]))
    f = _Rhs(p, atmosphere, clipped=True)
    # the nodes on the massless chord; the kernel's order: the subsatellite, then from the top
    s = np.zeros(6 * n)
    s[0:3] = chord
    for j in range(1, n):
        s[6 * j : 6 * j + 3] = chord * (j / n)
    pos = _positions(n)
    acc = pos + 3
    res = f(s)[acc]
    for _ in range(MAX_NEWTON):
        step = np.linalg.solve(f.jacobian(s, pos)[acc], -res)
        scale = 1.0
        while True:  # backtracking: the residual must shrink
            trial = s.copy()
            trial[pos] += scale * step
            r2 = f(trial)[acc]
            if np.linalg.norm(r2) < np.linalg.norm(res) or scale < 1e-3:
                break
            scale *= 0.5
        s, res = trial, r2
        if np.abs(scale * step).max() < SHAPE_TOLERANCE:
            break
    else:
        raise SimulationError(
            f"no static shape: Newton did not converge for a {p.length_m / 1e3:g} km tether "
            f"of {p.tether_density_kg_m * 1e3:g} kg/km under a {p.mass_kg:g} kg subsatellite"
        )
    if not (s[0] > 0.0 and np.isfinite(s).all()):
        raise SimulationError("no static shape: the tether does not hang below the orbiter")
    return Shape(p, _chain(s), s)


def shape_equilibria(shapes, atmosphere):
    """The Equilibria of static shapes: the subsatellite's position, the density there.

    Args:
        shapes: Shape of each point (one number of segments).
        atmosphere: the density model.

    Returns:
        tethersat.analysis.stability.Equilibria: x, y, z of the subsatellite [-], l N times
        the lowest segment's length [-], delta and lambda_l at its altitude.
    """
    ps = ParamBatch.of([sh.params for sh in shapes])
    end = np.array([sh.nodes[-1] for sh in shapes])
    low = np.array([np.linalg.norm(sh.nodes[-1] - sh.nodes[-2]) for sh in shapes])
    h = altitude_m(ps.orbit_radius_m, end[:, 0], ps.length_m)
    aero = ps.aero & (ps.Pi_A > 0.0)
    delta = np.where(aero, atmosphere.delta_array(h), 0.0)
    lam = np.where(aero, -ps.length_m * np.asarray(atmosphere.log_gradient(h)), 0.0)
    return Equilibria(end[:, 0], end[:, 1], end[:, 2], low * ps.segments, delta, lam, ps)


@dataclass(frozen=True)
class TetherMode:
    """One pair of eigenvalues of the linearised N-node model, named by its shape."""

    kind: str
    """pitch, roll, elastic, elastic-n (n >= 2), string-inplane-n, string-outofplane-n."""
    eigenvalue_omega: complex
    """The upper eigenvalue of the pair [-] (units of omega)."""
    omega_rad_s: float
    """The orbit rate [rad/s]."""

    @property
    def frequency_omega(self) -> float:
        """The pair's frequency [-] (units of omega)."""
        return abs(self.eigenvalue_omega.imag)

    @property
    def growth_rate_1_s(self) -> float:
        """Its growth rate [1/s] (> 0: divergent)."""
        return self.eigenvalue_omega.real * self.omega_rad_s

    def as_dict(self) -> dict:
        """{kind, frequency_omega, growth_rate_1_s}."""
        return {
            "kind": self.kind,
            "frequency_omega": self.frequency_omega,
            "growth_rate_1_s": self.growth_rate_1_s,
        }


def state_jacobian(shape: Shape, atmosphere) -> np.ndarray:
    """The kernel's right-hand side linearised about the shape at rest (6N, 6N) [-].

    Args:
        shape: the static shape.
        atmosphere: the density model.

    Returns:
        np.ndarray: d(rhs)/d(state) by central differences.
    """
    f = _Rhs(shape.params, atmosphere, clipped=False)
    return f.jacobian(shape.state, range(len(shape.state)))


@dataclass(frozen=True)
class ModalBasis:
    """The eigen-decomposition of the linearised N-node model about its shape, each
    eigenvector named by its pair's kind (``tether_modes``)."""

    eigenvalues: np.ndarray
    """(6 N,) complex [-] (units of omega)."""
    vectors: np.ndarray
    """(6 N, 6 N) complex: column j is eigenvalue j's eigenvector."""
    kinds: tuple[str, ...]
    """The kind of each column."""
    upper: tuple[int, ...]
    """One column of each pair: the upper of a complex pair, the larger of a real pair."""


def modal_basis(shape: Shape, atmosphere) -> ModalBasis:
    """The modes of the N-node tether about its shape, every eigenvector named: a pair by
    the direction its nodes move in most (``direction``) and its rank by frequency there.

    Args:
        shape: the static shape.
        atmosphere: the density model.

    Returns:
        ModalBasis: the eigenvalues, the eigenvectors and their kinds.
    """
    n = shape.params.segments
    sig, vec = np.linalg.eig(state_jacobian(shape, atmosphere))
    axes = node_axes(shape.nodes)
    upper = [j for j in range(len(sig)) if sig[j].imag > 1e-9 * abs(sig[j])]
    real = sorted((j for j in range(len(sig)) if abs(sig[j].imag) <= 1e-9 * abs(sig[j])),
                  key=lambda j: -sig[j].real)  # fmt: skip
    upper += real[: len(real) // 2]
    groups: dict[str, list] = {d: [] for d in DIRECTIONS}
    for j in upper:
        groups[direction(axes, vec[_positions(n), j].reshape(n, 3))[0]].append(j)
    kinds = [""] * len(sig)
    for group, js in groups.items():
        for r, j in enumerate(sorted(js, key=lambda j: abs(sig[j].imag))):
            kinds[j] = MODE_KIND[group](r)
    # the other of each pair: a complex pair's conjugate; a real pair's smaller, named as the
    # larger one whose eigenvector it is nearest
    for j in set(range(len(sig))) - set(upper):
        if abs(sig[j].imag) > 1e-9 * abs(sig[j]):
            kinds[j] = kinds[int(np.argmin(np.abs(sig - np.conj(sig[j]))))]
        else:
            near = max(real[: len(real) // 2], key=lambda u: abs(vec[:, u].conj() @ vec[:, j]))
            kinds[j] = kinds[near]
    return ModalBasis(sig, vec, tuple(kinds), tuple(upper))


def mode_shape(shape: Shape, basis: ModalBasis, kind: str) -> tuple[np.ndarray, float] | None:
    """A named mode's motion in its own direction (across the tether in the plane, out of it,
    or along it) at each node from the orbiter down, scaled so that its largest swing is +1.

    Args:
        shape: the static shape.
        basis: its modal basis (``modal_basis``).
        kind: the mode's kind (``TetherMode.kind``: "pitch", "string-outofplane-2", ...).

    Returns:
        tuple: (N + 1,) the motion [-], the orbiter's 0 first and the subsatellite's last, and
        the mode's frequency [-] (units of omega); None when the basis has no such mode.
    """
    js = [j for j in basis.upper if basis.kinds[j] == kind]
    if not js:
        return None
    j, n = js[0], shape.params.segments
    _, part = direction(node_axes(shape.nodes), basis.vectors[_positions(n), j].reshape(n, 3))
    # the state's order (the subsatellite first) to the chain's, the orbiter fixed on top
    chain = np.concatenate([[0.0], part[1:], part[:1]])
    big = chain[np.argmax(np.abs(chain))]
    return (chain * np.conj(big) / abs(big) ** 2).real, abs(basis.eigenvalues[j].imag)


def tether_modes(shape: Shape, atmosphere) -> list[TetherMode]:
    """The modes of the N-node tether about its shape: 3 N pairs, slowest first by kind.

    Args:
        shape: the static shape.
        atmosphere: the density model.

    Returns:
        list: TetherMode, ordered pitch, roll, elastic, then the string modes in and out of
        the plane and the higher elastic modes, each kind by frequency.
    """
    return basis_modes(shape.params, modal_basis(shape, atmosphere))


def basis_modes(p: SystemParams, basis: ModalBasis) -> list[TetherMode]:
    """A modal basis's pairs as TetherModes, in ``tether_modes``' order."""
    sig = basis.eigenvalues
    modes = [TetherMode(basis.kinds[j], complex(sig[j]), p.omega) for j in basis.upper]
    first = {"pitch": 0, "roll": 1, "elastic": 2}
    return sorted(modes, key=lambda m: (first.get(m.kind, 3), m.frequency_omega))


def pitch_growth_rate_1_s(p: SystemParams, atmosphere) -> float:
    """The pitch pair's growth rate about p's static shape on the circular equatorial orbit
    [1/s] (> 0: the libration diverges).

    Args:
        p: the parameter point.
        atmosphere: the density model.

    Returns:
        float: the growth rate [1/s].
    """
    modes = tether_modes(static_shape(p, atmosphere), atmosphere)
    return next(m.growth_rate_1_s for m in modes if m.kind == "pitch")
