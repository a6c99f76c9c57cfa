"""Many-body part of granlab's reference kernel (DESIGN 6): spheres with translation and
rotation, the container's base and cylinder, bodies moving vertically with mass and a load
(discs: lid, plate, surcharge; the DCP cone-rod), gravity; velocity Verlet (as LAMMPS nve/sphere) or the fourth-order
Runge-Kutta integrator DEMP-3D used (report 9.5.2).

Written from DESIGN 2 and the memo (report Appendix D), vectorised with numpy, not from LAMMPS:
Hertz normal force with Tsuji damping d^(1/4) (alpha taken directly); Mindlin tangential force
on the effective tangential overlap xi, rotated with the contact plane and the pair's mean spin
about the normal (memo eq. 2), incremented while sticking, set to the limit in the trial-force
direction when sliding, zeroed when the contact opens (eq. 11-12); Coulomb limit mu Fn on the
net normal force after the moisture attraction, 0 in tension; contact point mid-way in the
overlap (eq. 1). Flat walls count as infinite radius and mass (R_eff, m_eff of the particle).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from granlab.physics import moisture as moist
from granlab.physics.cells import candidate_pairs

GRAVITY = 9.81


@dataclass(frozen=True)
class Law:
    """One kind of contact (particle-particle or particle-wall): memo eqs. 14-16 inputs."""

    e_eff: float
    g_eff: float
    alpha: float
    mu: float


@dataclass(frozen=True)
class Moisture:
    """The moisture attraction between particles (DESIGN 2), s = half the surface gap."""

    form: str = "none"          # none | exponential | suction | bridge
    fmax: float = 0.0
    rm: float = 1.0
    scr: float = 0.0
    tau: float = 0.0
    volume: float = 0.0
    theta: float = 0.0
    gamma: float = 0.0

    def reach(self, rmax: float) -> float:
        """Largest full surface gap with attraction."""
        return {"exponential": 2.0 * self.scr, "suction": rmax,
                "bridge": moist.rupture_gap(self.volume, self.theta) if self.volume else 0.0}.get(self.form, 0.0)

    def force(self, s: np.ndarray, ri: np.ndarray, rj: np.ndarray) -> np.ndarray:
        if self.form == "exponential":
            return moist.exponential_force(s, self.fmax, self.rm, self.scr)
        if self.form == "suction":
            return moist.suction_force(s, ri, rj, self.tau)
        if self.form == "bridge":
            return np.array([moist.bridge_force(a, b, c, self.volume, self.theta, self.gamma)
                             for a, b, c in zip(s, ri, rj)])
        return np.zeros_like(s)

    def body_force(self, s: np.ndarray, r: np.ndarray, rbody: np.ndarray) -> np.ndarray:
        """Against a body (fix granlab/body 'moisture pair'): a face (rbody 0) has no radius of its
        own, so the suction's R0 is the particle's and the bridge sees a plane (Derjaguin 2 r)."""
        partner = np.where(rbody > 0.0, rbody, np.inf) if self.form == "bridge" else r
        return self.force(s, r, partner)


@dataclass
class Disc:
    """A rigid disc moving vertically (lid, plate, surcharge): a solid cylinder of radius R and
    thickness H, its bottom face at z."""

    radius: float
    mass: float
    z: float
    vz: float = 0.0
    load: Callable[[float], float] = lambda t: 0.0   # downward applied force (N) at time t
    force: float = 0.0                                 # contact force on the disc (N, + up)
    thickness: float = 0.02

    def contact(self, z: float, x: np.ndarray, r: np.ndarray):
        """Overlap, normal (disc -> particle) and radius of curvature (0: faces and rim count as
        a wall, R_eff the particle's)."""
        delta, n = disc_contact(self, z, x, r)
        return delta, n, np.zeros(len(r))


@dataclass
class ConeRod:
    """The DCP cone-rod moving vertically (report 4.3.3): a rod of radius rod_radius above a cone
    of apex angle apex_deg that ends in a tip sphere of radius tip_radius, tangent to the cone;
    z is the tip's lowest point, the axis at axis (x, y). The same profile as fix granlab/body's."""

    rod_radius: float
    apex_deg: float
    tip_radius: float
    mass: float
    z: float
    vz: float = 0.0
    load: Callable[[float], float] = lambda t: 0.0
    force: float = 0.0
    axis: tuple[float, float] = (0.0, 0.0)

    def contact(self, z: float, x: np.ndarray, r: np.ndarray):
        """Overlap, normal (body -> particle) and the body's radius of curvature at the contact
        (the tip sphere's; 0 on the faces) of spheres against the cone-rod."""
        th = np.radians(0.5 * self.apex_deg)
        st, ct = np.sin(th), np.cos(th)
        p = x - np.array([self.axis[0], self.axis[1], 0.0])
        rho = np.hypot(p[:, 0], p[:, 1])
        er = np.column_stack([p[:, 0], p[:, 1]]) / np.maximum(rho, 1e-300)[:, None]
        zc = z + self.tip_radius                     # the tip sphere's centre
        za = zc - self.tip_radius / st               # the cone's apex
        zb = za + self.rod_radius * ct / st          # where the cone meets the rod
        t = rho * st + (p[:, 2] - za) * ct           # along the generatrix from the apex
        t1, t2 = self.tip_radius * ct / st, self.rod_radius / st
        tip, face = t < t1, (t >= t1) & (t <= t2)
        rod, rim = (t > t2) & (p[:, 2] >= zb), (t > t2) & (p[:, 2] < zb)
        dist = np.empty(len(r))
        n = np.zeros((len(r), 3))
        d = p - np.array([0.0, 0.0, zc])
        dist[tip] = np.linalg.norm(d[tip], axis=1) - self.tip_radius
        n[tip] = d[tip] / np.maximum(dist[tip] + self.tip_radius, 1e-300)[:, None]
        dist[face] = rho[face] * ct - (p[face, 2] - za) * st
        n[face] = np.column_stack([ct * er[face], np.full(face.sum(), -st)])
        dist[rod] = rho[rod] - self.rod_radius
        n[rod, :2] = er[rod]
        e = p[rim] - np.column_stack([self.rod_radius * er[rim], np.full(rim.sum(), zb)])
        dist[rim] = np.linalg.norm(e, axis=1)
        n[rim] = e / np.maximum(dist[rim], 1e-300)[:, None]
        return r - dist, n, np.where(tip, self.tip_radius, 0.0)


@dataclass
class Bed:
    """The particles' state (SI)."""

    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    r: np.ndarray
    m: np.ndarray

    @property
    def inertia(self) -> np.ndarray:
        return 0.4 * self.m * self.r**2


def disc_contact(disc: Disc, z: float, x: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Overlap and normal (disc -> particle) of spheres against a solid disc: the sphere's centre
    to the nearest point of the disc (its faces, its rim edge, its side), centres outside it."""
    rho = np.hypot(x[:, 0], x[:, 1])
    er = np.column_stack([x[:, 0], x[:, 1]]) / np.maximum(rho, 1e-300)[:, None]
    near = np.column_stack([np.minimum(rho, disc.radius)[:, None] * er,
                            np.clip(x[:, 2], z, z + disc.thickness)])
    d = x - near
    dist = np.linalg.norm(d, axis=1)
    return r - dist, d / np.maximum(dist, 1e-300)[:, None]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.cross(a, b)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def rotate_history(xi: np.ndarray, n: np.ndarray, spin: np.ndarray, dt: float) -> np.ndarray:
    """xi turned with the mean spin about the normal and projected into the contact plane, its
    length kept (memo eq. 2)."""
    if len(xi) == 0:
        return xi
    length = np.linalg.norm(xi, axis=1)
    p = xi + (spin * dt)[:, None] * cross(n, xi)
    p -= dot(p, n)[:, None] * n
    plen = np.linalg.norm(p, axis=1)
    scale = np.divide(length, plen, out=np.zeros_like(length), where=plen > 0.0)
    return p * scale[:, None]


def rotate_history_plane_first(xi: np.ndarray, n: np.ndarray, spin: np.ndarray, dt: float) -> np.ndarray:
    """memo eq. 2 in its own order, as fix granlab/body turns a wall's overlap: projected into
    the new contact plane, its length kept, then turned about the normal by the spin."""
    if len(xi) == 0:
        return xi
    length = np.linalg.norm(xi, axis=1)
    p = xi - dot(xi, n)[:, None] * n
    plen = np.linalg.norm(p, axis=1)
    p *= np.divide(length, plen, out=np.zeros_like(length), where=plen > 0.0)[:, None]
    return p + (spin * dt)[:, None] * cross(n, p)


TANGENTIAL_RULES = ("memo", "incremental", "demp")


def tangential_forces(rule: str, ks, gs, xi, vt, n, ftmax, dt, advance: bool = True):
    """Tangential force and the overlap to store under one rule (docs/contact-law.md; the same
    steps as the plugin's granlab_tangential.h). xi: the stored overlap made ready for the step
    (memo, incremental: turned into the contact plane; demp: the unrotated sum S). Not advancing
    (a run's set-up): the force of the stored overlap as it is, capped."""
    if not advance:
        spring = xi - dot(xi, n)[:, None] * n if rule == "demp" else xi
        return capped(-ks * spring - gs * vt, ftmax)[0], xi
    if rule == "memo":
        # memo eq. 11: the stick test on the trial force of the rotated overlap, before the increment
        trial = -ks * xi - gs * vt
        tmag = np.linalg.norm(trial, axis=1)
        stick = tmag <= ftmax
        slide_dir = np.divide(trial, tmag[:, None], out=np.zeros_like(trial), where=tmag[:, None] > 0.0)
        xi = np.where(stick[:, None], xi + vt * dt, -(ftmax[:, None] / ks) * slide_dir)
        return capped(-ks * xi - gs * vt, ftmax)[0], xi     # memo eq. 12
    xi = xi + vt * dt
    # demp (report 9.5.1): the summed increments projected onto the current contact plane
    spring = xi - dot(xi, n)[:, None] * n if rule == "demp" else xi
    ft, slide = capped(-ks * spring - gs * vt, ftmax)
    return ft, np.where(slide[:, None], -(ft + gs * vt) / ks, xi)   # slid: spring = F - dashpot


def capped(ft, ftmax):
    """ft scaled to the Coulomb limit where it exceeds it (memo eq. 12), and where it did."""
    fmag = np.linalg.norm(ft, axis=1)
    over = fmag > ftmax
    scale = np.divide(ftmax, fmag, out=np.zeros_like(fmag), where=fmag > 0.0)
    return np.where(over[:, None], ft * scale[:, None], ft), over


def contact_forces(law: Law, reff, meff, delta, vn, vt, xi, fm, dt, convention: str = "memo",
                   rule: str = "memo", n=None, advance: bool = True):
    """Normal force (signed net, memo eqs. 9-10), tangential force and new xi (eqs. 11-12, or
    the tangential ``rule``; n the contact normals, needed by demp).

    convention 'lammps' applies LAMMPS granular's rules instead (pair granular's source, granular_model.cpp), to show that
    the engines differ only there: the incremental rule, the total force capped at mu |Fn|."""
    sd = np.sqrt(delta)
    qd = np.sqrt(sd)
    kn = 4.0 / 3.0 * np.sqrt(reff) * law.e_eff
    kt = 8.0 * np.sqrt(reff) * law.g_eff
    gn, gt = law.alpha * np.sqrt(meff * kn), law.alpha * np.sqrt(meff * kt)
    fn = kn * delta * sd - gn * qd * vn - fm
    ks, gs = (kt * sd)[:, None], (gt * qd)[:, None]
    if convention == "lammps":
        rule, ftmax = "incremental", law.mu * np.abs(fn)
    else:
        ftmax = np.where(fn > 0.0, law.mu * fn, 0.0)
    ft, xi_new = tangential_forces(rule, ks, gs, xi, vt, n, ftmax, dt, advance)
    return fn, ft, xi_new


@dataclass
class Kernel:
    """Particles in a cylinder (radius rc; rc = 0: no cylinder) on a base at z = 0, with discs."""

    bed: Bed
    pp: Law
    pw: Law
    dt: float
    rc: float = 0.0
    base: bool = True
    discs: list[Disc] = field(default_factory=list)
    moisture: Moisture = field(default_factory=Moisture)
    gravity: float = GRAVITY
    integrator: str = "verlet"      # verlet | rk4
    convention: str = "memo"        # memo | lammps (sliding rule and lever arms, for cross-checks)
    tangential_rule: str = "memo"   # memo | incremental | demp (docs/contact-law.md)
    body_moisture: bool = False     # the discs' and cone's contacts take the moisture (report App. C)
    time: float = 0.0
    skin: float = 0.0

    def __post_init__(self) -> None:
        if self.tangential_rule not in TANGENTIAL_RULES:
            raise ValueError(f"tangential_rule must be one of {TANGENTIAL_RULES}, not {self.tangential_rule!r}")
        n = len(self.bed.r)
        self.skin = self.skin or 0.2 * float(self.bed.r.min())
        self.reach = self.moisture.reach(float(self.bed.r.max()))
        self.keys = np.empty(0, dtype=np.int64)       # pair history: sorted i * n + j (i < j)
        self.xi = np.empty((0, 3))
        self.wall_xi = {name: np.zeros((n, 3)) for name in self.walls()}
        self.rebuild(self.bed.x)
        # the set-up's forces take the stored overlaps as they are (as a LAMMPS run's set-up does)
        self.advancing = False
        self.f, self.tq, self.disc_f = self.forces(self.bed.x, self.bed.v, self.bed.w, self.disc_state(), commit=False)
        self.advancing = True

    def walls(self) -> list[str]:
        return (["base"] if self.base else []) + (["cylinder"] if self.rc else []) + \
            [f"disc{k}" for k in range(len(self.discs))]

    def disc_state(self) -> np.ndarray:
        return np.array([[d.z, d.vz] for d in self.discs]).reshape(-1, 2)

    # ---- neighbour list: candidate pairs within skin + moisture reach, rebuilt on motion ----

    def rebuild(self, x: np.ndarray) -> None:
        self.pi, self.pj = candidate_pairs(x, self.bed.r, self.skin + self.reach)
        self.x_built = x.copy()

    def maybe_rebuild(self, x: np.ndarray) -> None:
        if np.max(np.linalg.norm(x - self.x_built, axis=1), initial=0.0) > 0.5 * self.skin:
            self.rebuild(x)

    # ---- forces ---------------------------------------------------------------------------

    def pair_forces(self, x, v, w, f, tq, commit: bool) -> None:
        b = self.bed
        i, j = self.pi, self.pj
        d = x[i] - x[j]
        dist = np.linalg.norm(d, axis=1)
        ri, rj = b.r[i], b.r[j]
        delta = ri + rj - dist
        near = delta > -self.reach if self.moisture.form != "none" else delta > 0.0
        i, j, d, dist, ri, rj, delta = i[near], j[near], d[near], dist[near], ri[near], rj[near], delta[near]
        n = d / dist[:, None]                                      # from j to i
        fm = self.moisture.force(-0.5 * delta, ri, rj) if self.moisture.form != "none" else np.zeros_like(delta)
        apart = delta <= 0.0
        fc = np.zeros_like(d)
        fc[apart] = -fm[apart, None] * n[apart]                    # attraction only
        c = ~apart
        keys = i[c] * len(b.r) + j[c]
        xi = self.lookup(keys)
        ic, jc, nc, dc = i[c], j[c], n[c], delta[c]
        # contact point mid-way in the overlap (memo eq. 1), where the torques act; LAMMPS granular
        # takes the velocity at the radii (pair granular)
        ai, aj = ri[c] - 0.5 * dc, rj[c] - 0.5 * dc
        half = 0.0 if self.convention == "lammps" else 0.5
        wsum = (ri[c] - half * dc)[:, None] * w[ic] + (rj[c] - half * dc)[:, None] * w[jc]
        vr = v[ic] - v[jc] - cross(wsum, nc)
        vn = dot(vr, nc)
        vt = vr - vn[:, None] * nc
        spin = 0.5 * dot(w[ic] + w[jc], nc)
        xi = self.turned(xi, nc, spin)
        reff = ri[c] * rj[c] / (ri[c] + rj[c])
        meff = b.m[ic] * b.m[jc] / (b.m[ic] + b.m[jc])
        fn, ft, xi_new = contact_forces(self.pp, reff, meff, dc, vn, vt, xi, fm[c], self.dt, self.convention,
                                        self.tangential_rule, nc, self.advancing)
        fc[c] = fn[:, None] * nc + ft
        if commit:
            self.keys, self.xi = keys, xi_new
            order = np.argsort(self.keys)
            self.keys, self.xi = self.keys[order], self.xi[order]
        np.add.at(f, i, fc)
        np.add.at(f, j, -fc)
        arm_t = cross(nc, ft)
        np.add.at(tq, ic, -ai[:, None] * arm_t)
        np.add.at(tq, jc, -aj[:, None] * arm_t)

    def turned(self, xi: np.ndarray, n: np.ndarray, spin: np.ndarray, wall: bool = False) -> np.ndarray:
        """The stored overlap made ready for this step: turned with the contact plane (memo eq.
        2; a pair as pair granlab/hill, a wall as fix granlab/body orders the two turns), except
        under the demp rule, which sums its increments unrotated (report 9.5.1)."""
        if self.tangential_rule == "demp" or not self.advancing:
            return xi
        # LAMMPS granular only projects the overlap: no turn with the spin
        turn = rotate_history_plane_first if wall else rotate_history
        return turn(xi, n, 0.0 * spin if self.convention == "lammps" else spin, self.dt)

    def lookup(self, keys: np.ndarray) -> np.ndarray:
        xi = np.zeros((len(keys), 3))
        if len(self.keys) and len(keys):
            pos = np.searchsorted(self.keys, keys)
            pos = np.minimum(pos, len(self.keys) - 1)
            hit = self.keys[pos] == keys
            xi[hit] = self.xi[pos[hit]]
        return xi

    def wall_contacts(self, name: str, x: np.ndarray, discs: np.ndarray):
        """Particles touching a wall, or within the moisture reach of a moist body: their
        indices, overlap, normal (wall -> particle), the wall's vertical velocity, R_eff and the
        moisture attraction."""
        r = self.bed.r
        rbody = np.zeros(len(r))
        if name == "base":
            delta = r - x[:, 2]
            n = np.tile([0.0, 0.0, 1.0], (len(r), 1))
            vwall = np.zeros(len(r))
        elif name == "cylinder":
            rho = np.hypot(x[:, 0], x[:, 1])
            delta = rho + r - self.rc
            n = -np.column_stack([x[:, 0], x[:, 1], np.zeros(len(r))]) / np.maximum(rho, 1e-300)[:, None]
            vwall = np.zeros(len(r))
        else:
            k = int(name[4:])
            delta, n, rbody = self.discs[k].contact(discs[k][0], x, r)
            vwall = np.full(len(r), discs[k][1])
        moist = self.body_moisture and name.startswith("disc") and self.moisture.form != "none"
        idx = np.nonzero(delta > (-self.moisture.reach(r) if moist else 0.0))[0]
        # R_eff: the particle's against a face, r rb / (r + rb) on a curved body (the cone's tip)
        reff = np.where(rbody[idx] > 0.0, r[idx] * rbody[idx] / (r[idx] + rbody[idx]), r[idx])
        fm = (self.moisture.body_force(-0.5 * delta[idx], r[idx], rbody[idx]) if moist
              else np.zeros(len(idx)))
        return idx, delta[idx], n[idx], vwall[idx], reff, fm

    def wall_forces(self, x, v, w, discs, f, tq, commit: bool) -> np.ndarray:
        b = self.bed
        disc_f = np.zeros(len(self.discs))
        for name in self.walls():
            idx, delta, n, vwall, reff, fm = self.wall_contacts(name, x, discs)
            xi_all = self.wall_xi[name]
            apart = delta <= 0.0
            fc_apart = -fm[apart, None] * n[apart]                 # attraction only, through the centre
            ia, idx, delta, n, vwall, reff, fm = (idx[apart], idx[~apart], delta[~apart], n[~apart],
                                                  vwall[~apart], reff[~apart], fm[~apart])
            arm = b.r[idx] - (0.0 if self.convention == "lammps" else 0.5) * delta
            # the particle's surface against the wall's at the contact point (arm -arm n)
            vr = v[idx] - cross(arm[:, None] * w[idx], n) - vwall[:, None] * np.array([0.0, 0.0, 1.0])
            vn = dot(vr, n)
            vt = vr - vn[:, None] * n
            xi = self.turned(xi_all[idx], n, 0.5 * dot(w[idx], n), wall=True)
            fn, ft, xi_new = contact_forces(self.pw, reff, b.m[idx], delta, vn, vt, xi, fm,
                                            self.dt, self.convention, self.tangential_rule, n, self.advancing)
            fc = fn[:, None] * n + ft
            np.add.at(f, ia, fc_apart)
            if commit:
                fresh = np.zeros_like(xi_all)
                fresh[idx] = xi_new
                self.wall_xi[name] = fresh
            np.add.at(f, idx, fc)
            np.add.at(tq, idx, -arm[:, None] * cross(n, ft))
            if name.startswith("disc"):
                disc_f[int(name[4:])] = -fc[:, 2].sum() - fc_apart[:, 2].sum()
        return disc_f

    def forces(self, x, v, w, discs, commit: bool):
        b = self.bed
        f = np.zeros_like(x)
        f[:, 2] -= b.m * self.gravity
        tq = np.zeros_like(x)
        self.pair_forces(x, v, w, f, tq, commit)
        disc_f = self.wall_forces(x, v, w, discs, f, tq, commit)
        return f, tq, disc_f

    def disc_acceleration(self, disc_f: np.ndarray, t: float) -> np.ndarray:
        return np.array([(fd - d.load(t)) / d.mass - self.gravity for d, fd in zip(self.discs, disc_f)])

    # ---- integration ----------------------------------------------------------------------

    def step(self) -> None:
        if self.integrator == "rk4":
            self.rk4_step()
        else:
            self.verlet_step()
        for k, d in enumerate(self.discs):
            d.force = float(self.disc_f[k])

    def verlet_step(self) -> None:
        """Velocity Verlet, forces from the new positions and half-step velocities (as LAMMPS)."""
        b, dt = self.bed, self.dt
        inertia = b.inertia
        discs = self.disc_state()
        acc_d = self.disc_acceleration(self.disc_f, self.time)
        b.v += 0.5 * dt * self.f / b.m[:, None]
        b.w += 0.5 * dt * self.tq / inertia[:, None]
        b.x += dt * b.v
        discs[:, 1] += 0.5 * dt * acc_d
        discs[:, 0] += dt * discs[:, 1]
        self.time += dt
        self.maybe_rebuild(b.x)
        self.f, self.tq, self.disc_f = self.forces(b.x, b.v, b.w, discs, commit=True)
        b.v += 0.5 * dt * self.f / b.m[:, None]
        b.w += 0.5 * dt * self.tq / inertia[:, None]
        discs[:, 1] += 0.5 * dt * self.disc_acceleration(self.disc_f, self.time)
        self.set_discs(discs)

    def rk4_step(self) -> None:
        """Classical RK4 on (x, v, w, discs); the tangential overlaps advance once per step, from
        the state at its end (the memo's incremental rule is not a differential equation)."""
        b, dt, t0 = self.bed, self.dt, self.time
        inertia = b.inertia
        y0 = (b.x.copy(), b.v.copy(), b.w.copy(), self.disc_state())

        def deriv(y, t):
            x, v, w, discs = y
            f, tq, disc_f = self.forces(x, v, w, discs, commit=False)
            acc_d = self.disc_acceleration(disc_f, t)
            return v, f / b.m[:, None], tq / inertia[:, None], np.column_stack([discs[:, 1], acc_d])

        def shift(y, k, h):
            return tuple(a + h * da for a, da in zip(y, k))

        self.maybe_rebuild(b.x)
        k1 = deriv(y0, t0)
        k2 = deriv(shift(y0, k1, 0.5 * dt), t0 + 0.5 * dt)
        k3 = deriv(shift(y0, k2, 0.5 * dt), t0 + 0.5 * dt)
        k4 = deriv(shift(y0, k3, dt), t0 + dt)
        y1 = tuple(a + dt / 6.0 * (p + 2.0 * q + 2.0 * r + s) for a, p, q, r, s in zip(y0, k1, k2, k3, k4))
        b.x[:], b.v[:], b.w[:] = y1[0], y1[1], y1[2]
        self.time = t0 + dt
        self.f, self.tq, self.disc_f = self.forces(b.x, b.v, b.w, y1[3], commit=True)
        self.set_discs(y1[3])

    def set_discs(self, discs: np.ndarray) -> None:
        for d, (z, vz) in zip(self.discs, discs):
            d.z, d.vz = float(z), float(vz)

    def run(self, seconds: float, every: int = 0, sample: Callable[["Kernel"], None] | None = None) -> None:
        for k in range(int(round(seconds / self.dt))):
            self.step()
            if sample and every and k % every == 0:
                sample(self)
