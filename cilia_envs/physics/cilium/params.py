"""Parameters of the single-cilium chain (SI section 2 and its parameter table).

Every quantity is in SI units. The paper leaves several points open; each one is a field here, and
its docstring says what the paper writes and which reading the default takes. Derived quantities
(segment length, nodal masses, spring constants) are properties, computed from the fields on
access, so they can never go stale.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np

from cilia_envs.validation import (
    check_bool,
    check_choice,
    check_int,
    check_positive,
    check_real,
    fail,
)

MassSplit = Literal["half", "segment"]
BendingSite = Literal["node", "midpoint"]
FrictionLaw = Literal["regularized", "set-valued"]

_MASS_SPLITS = ("half", "segment")
_BENDING_SITES = ("node", "midpoint")
#: The ground friction laws (see :attr:`CiliumParams.friction_law`).
FRICTION_LAWS = ("regularized", "set-valued")


@dataclasses.dataclass(frozen=True)
class CiliumParams:
    """Physical and numerical parameters of one vibrated cilium.

    The chain has ``n_nodes`` nodes numbered from the base (node 0, attached to the walker body,
    wide end) to the tip (node N-1, narrow end, which touches the plate). Node 0 is slaved to
    node 1 (the top segment stays vertical with its rest length), so nodes 0 and 1 move as one
    translating *top body* that carries the load.

    Attributes:
        n_nodes: N, number of nodes (paper: 12).
        length: L, m, unloaded length (paper: 6e-3; the Instron sample is this cilium x5).
        width_base: w_base, m, in-plane width at the base (paper: 6 mm / 5 = 1.2e-3).
        width_tip: w_tip, m, in-plane width at the tip (paper: 1 mm / 5 = 0.2e-3).
        thickness: t, m, constant out-of-plane depth (paper: 7.5 mm / 5 = 1.5e-3).
        young_modulus: E, Pa (paper: 1.2e6).
        cilium_mass: M_total, kg, mass of the whole cilium (paper's W_total: 2.0e-4 kg; note a
            silicone density of about 1.1e3 kg/m^3 would give only 6.9e-6 kg).
        mass_split: how segment masses go to nodes. ``"half"``: each segment gives half its mass to
            each end node (SI 2.A, "distributed to its adjacent nodes"); ``"segment"``: node i >= 1
            takes the whole segment above it and node 0 none (SI 2.C.1's formula, N-1 masses).
        bending_site: where I(z) of the torsional spring at node i is evaluated. ``"node"``:
            z = i L_seg (SI 2.C.3); ``"midpoint"``: z = (i - 1/2) L_seg, the midpoint of the
            segment above the node (SI 2.A, "evaluate the geometric properties at the midpoints").
        g: m/s^2, gravitational acceleration (paper: 9.8).
        frequency: f, Hz, plate vibration frequency (paper: 40).
        z0: m, plate offset in z_ground(t) = A sin(2 pi f t) + z0 (paper: "a positive vertical
            offset", value not given; it only shifts the frame, default 0).
        k_N: N/m, penalty stiffness of the ground (paper's table: "F_N = 200 N", read as 200 N/m).
        mu_g: ground friction coefficient (paper: 5.0).
        friction_reg: beta, s/m, in F_x = -mu_g F_N (1 - exp(-beta |v_x|)) sgn(v_x)
            (paper: 10, units implied by SI velocities). Used by the ``"regularized"`` law only.
        friction_law: the ground friction law. ``"regularized"`` (default, the paper's):
            F_x = -mu_g F_N (1 - exp(-beta |v_x|)) sgn(v_x), a smooth function of v_x that is
            zero at v_x = 0, so a tip can never be held exactly at rest. ``"set-valued"``: exact
            Coulomb friction with stick, F_x in -mu_g F_N Sgn(v_x), Sgn(0) = [-1, 1]: a contact
            node sticks (v_x = 0 exactly) while the other forces on it, over the step, stay
            within mu_g F_N, else it slides with |F_x| = mu_g F_N. Only the semi-implicit scheme
            takes it (an adaptive ODE solver needs a single-valued right-hand side).
        c_damp: kg/s, viscous damping -c_damp u' on every node in the lab frame (paper: 1e-3,
            units not given).
        load_mass: kg, mass carried by the top body: adds inertia and the weight load_mass g.
            Default 8.2e-3 N / g = 8.37e-4 kg: the table's W_body = 8.2e-3 "kg" read as a weight
            in N, which is one cilium's share of the walker, (9 g + 12 g) / 25 = 0.84 g, and so
            carries that share's inertia. Other readings: 8.2e-3 kg (the table literally).
        load_force: N, extra downward force on the top body without inertia (default 0; the
            "weight without inertia" reading puts 8.2e-3 here and load_mass = 0).
        k_W: N/m, wall penalty stiffness acting on node 1 (paper: 150).
        track_length: L_track, m, distance between the walls at x = +-L_track/2 (paper: 0.2).
        walls: whether the walls act (paper's flag: True).
    """

    n_nodes: int = 12
    length: float = 6.0e-3
    width_base: float = 1.2e-3
    width_tip: float = 0.2e-3
    thickness: float = 1.5e-3
    young_modulus: float = 1.2e6
    cilium_mass: float = 2.0e-4
    mass_split: MassSplit = "half"
    bending_site: BendingSite = "node"
    g: float = 9.8
    frequency: float = 40.0
    z0: float = 0.0
    k_N: float = 200.0  # noqa: N815 (the paper's symbol)
    mu_g: float = 5.0
    friction_reg: float = 10.0
    friction_law: FrictionLaw = "regularized"
    c_damp: float = 1.0e-3
    load_mass: float = 8.2e-3 / 9.8
    load_force: float = 0.0
    k_W: float = 150.0  # noqa: N815 (the paper's symbol)
    track_length: float = 0.2
    walls: bool = True

    def __post_init__(self) -> None:
        check_int("n_nodes", self.n_nodes, at_least=3)
        for name in (
            "length",
            "width_base",
            "width_tip",
            "thickness",
            "young_modulus",
            "cilium_mass",
            "g",
            "frequency",
            "k_N",
            "friction_reg",
            "track_length",
        ):
            check_positive(name, getattr(self, name))
        for name in ("mu_g", "c_damp", "load_mass", "load_force", "k_W"):
            check_positive(name, getattr(self, name), allow_zero=True)
        check_real("z0", self.z0)
        check_choice("mass_split", self.mass_split, _MASS_SPLITS)
        check_choice("bending_site", self.bending_site, _BENDING_SITES)
        check_choice("friction_law", self.friction_law, FRICTION_LAWS)
        check_bool("walls", self.walls)

    # ----------------------------------------------------------------------------- presets
    @classmethod
    def paper(cls) -> CiliumParams:
        """The default reading: W_body = 8.2e-3 N, the mass 0.84 g of one cilium's body share."""
        return cls()

    @classmethod
    def load_as_mass(cls) -> CiliumParams:
        """The table read literally: W_body = 8.2e-3 kg is a mass carried by the top body."""
        return cls(load_mass=8.2e-3, load_force=0.0)

    @classmethod
    def load_as_weight(cls) -> CiliumParams:
        """W_body = 8.2e-3 N as a force on the top body without any inertia."""
        return cls(load_mass=0.0, load_force=8.2e-3)

    @classmethod
    def readings(cls) -> dict[str, CiliumParams]:
        """The named readings of the paper's ambiguous load, for the CLI and the regime study."""
        return {
            "paper": cls.paper(),
            "load-as-weight": cls.load_as_weight(),
            "load-as-mass": cls.load_as_mass(),
        }

    def with_overrides(self, assignments: list[str]) -> CiliumParams:
        """A copy with ``"field=value"`` assignments applied (values parsed as numbers or bools).

        Raises:
            ValueError: malformed assignment, unknown field, or a value out of range.
        """
        names = {f.name: f for f in dataclasses.fields(self)}
        changes: dict[str, object] = {}
        for item in assignments:
            name, sep, text = item.partition("=")
            if not sep or name not in names:
                fail("an assignment", f"FIELD=VALUE with FIELD one of {', '.join(names)}", item)
            changes[name] = _parse(text, type(getattr(self, name)))
        return dataclasses.replace(self, **changes)

    def scaled(self, factor: float) -> CiliumParams:
        """The same cilium with every length multiplied by ``factor`` (mass by ``factor**3``).

        ``scaled(5.0)`` is the Instron sample of SI 1.C (30 mm long, 6 mm to 1 mm wide, 7.5 mm).
        """
        check_positive("factor", factor)
        return dataclasses.replace(
            self,
            length=self.length * factor,
            width_base=self.width_base * factor,
            width_tip=self.width_tip * factor,
            thickness=self.thickness * factor,
            cilium_mass=self.cilium_mass * factor**3,
        )

    # ------------------------------------------------------------------------ geometry
    @property
    def segment_length(self) -> float:
        """L_seg = L / (N - 1), m: rest length of every segment."""
        return self.length / (self.n_nodes - 1)

    def width(self, s: np.ndarray) -> np.ndarray:
        """w(s) = w_base + (w_tip - w_base) s / L, m, at distance ``s`` (m) from the base."""
        return self.width_base + (self.width_tip - self.width_base) * np.asarray(s) / self.length

    @property
    def segment_midpoints(self) -> np.ndarray:
        """(N-1,) m: z_{k_s,i} = (i - 1/2) L_seg, distance of segment i's midpoint from the base."""
        return (np.arange(1, self.n_nodes) - 0.5) * self.segment_length

    @property
    def segment_areas(self) -> np.ndarray:
        """(N-1,) m^2: A(z_{k_s,i}) = t w(z_{k_s,i})."""
        return self.thickness * self.width(self.segment_midpoints)

    # ------------------------------------------------------------------ springs and masses
    @property
    def k_s(self) -> np.ndarray:
        """(N-1,) N/m: axial stiffness k_s^(i) = E A(z_{k_s,i}) / L_seg of segment (i-1, i)."""
        return self.young_modulus * self.segment_areas / self.segment_length

    @property
    def k_b(self) -> np.ndarray:
        """(N,) N m/rad: torsional stiffness k_b^(i) = E I(z_{k_b,i}) / L_seg, I = t w^3 / 12.

        Entry i is the spring at node i, between segments (i-1, i) and (i, i+1); the two end
        nodes have none (0). Node 1's spring, against the vertical top segment, is the clamp.
        """
        i = np.arange(self.n_nodes, dtype=float)
        s = (
            i * self.segment_length
            if self.bending_site == "node"
            else (i - 0.5) * self.segment_length
        )
        inertia = self.thickness * self.width(s) ** 3 / 12.0
        k_b = self.young_modulus * inertia / self.segment_length
        k_b[0] = k_b[-1] = 0.0
        return k_b

    @property
    def node_masses(self) -> np.ndarray:
        """(N,) kg: lumped masses m_i, summing to M_total, in proportion to segment areas."""
        seg = self.cilium_mass * self.segment_areas / self.segment_areas.sum()
        m = np.zeros(self.n_nodes)
        if self.mass_split == "half":
            m[:-1] += 0.5 * seg
            m[1:] += 0.5 * seg
        else:
            m[1:] = seg
        return m

    @property
    def top_mass(self) -> float:
        """kg: inertia of the top body, m_0 + m_1 + load_mass."""
        m = self.node_masses
        return float(m[0] + m[1] + self.load_mass)

    @property
    def total_weight(self) -> float:
        """N: (M_total + load_mass) g + load_force, what the ground carries at rest."""
        return (self.cilium_mass + self.load_mass) * self.g + self.load_force

    def amplitude(self, gamma: float | np.ndarray) -> float | np.ndarray:
        """A = Gamma g / (2 pi f)^2, m: plate amplitude for peak acceleration ``gamma`` (in g)."""
        return np.asarray(gamma) * self.g / (2.0 * math.pi * self.frequency) ** 2


def _parse(text: str, kind: type) -> object:
    """``text`` as a value of the field's type (bool from true/false, int, float or str)."""
    if kind is bool:
        if text.lower() not in ("true", "false"):
            fail("a bool field", "true or false", text)
        return text.lower() == "true"
    if kind is int:
        return int(text)
    if kind is float:
        return float(text)
    return text
