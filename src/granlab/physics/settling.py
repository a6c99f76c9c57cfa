"""When a phase has settled: the report's conditions per phase, judged over a window of checks.

Report 4.2.1 / 4.3.1 (the drop): the resting particles' mean height changes by less than
1 mm/s and their mean vertical velocity by less than 1 mm/s^2. Report 4.2.3 / 4.3.3 (plate and
cone placement): the body's position and the particles' mean height change by less than 1 mm/s,
no velocity condition. The compaction's drops, the load's pauses and the blows end as the
placements do (a body resting on a resting bed); the bed's settling after compaction as the drop.

One check alone cannot carry these: in a resting bed the mean vertical velocity alternates in
sign from check to check (about 1e-2 m/s^2 on the paper LWD drop, ten times the threshold), and a
lid at the top of a bounce has no speed. So each condition is judged over the last `checks`
checks (settle.window_s): the height and velocity rates are the least-squares slopes of the
resting particles' mean height and mean vertical velocity over the window (their per-check
changes summed into levels), and a body's rate is the range of its height over the window
divided by the window's length (a bounce inside the window counts in full). A sawtooth of
amplitude A (m/s) between checks dt apart moves the velocity slope over N = W + 1 samples by at
most 6 A / (dt (N^2 - 1)) (the paper drop's +-1e-2 m/s^2 swings: 7e-5 m/s^2 over
the default 20 checks, 0.1 s). A bed's slow wandering is not averaged away so: on the demo drop's
resting bed (450 particles, 0.35-0.5 s) the per-check velocity rate has s.d. 1.1e-2 m/s^2, the
window's slope 4.0e-3 over 10 checks, 2.1e-3 over 20, 1.6e-3 over 30 (the height's slope
-1.3e-4 m/s, far below its limit): there the velocity condition is met by chance (at paper
scale, 33 times the particles, it should be about 5.7 times less noisy).
"""

from __future__ import annotations

from dataclasses import dataclass

HEIGHT, VELOCITY, BODY = "height", "velocity", "body"
BED_AT_REST = (HEIGHT, VELOCITY)          # report 4.2.1, 4.3.1
BODY_AT_REST = (HEIGHT, BODY)             # report 4.2.3, 4.3.3


def slope_weights(checks: int, dt: float) -> list[float]:
    """Weights a_k of the least-squares slope sum a_k y_k of levels y_k sampled at t_k = -k dt,
    k = 0 (now) .. checks."""
    ks = range(checks + 1)
    mean = 0.5 * checks
    spread = sum((k - mean) ** 2 for k in ks) * dt * dt
    return [-(k - mean) * dt / spread for k in ks]


def rate_weights(checks: int, dt: float) -> list[float]:
    """Weights b_m of the same slope written over the per-check rates r_m (m = 0 the latest check):
    the level k checks ago is y_0 - dt sum_{m < k} r_m, so b_m = -dt sum_{k > m} a_k."""
    a = slope_weights(checks, dt)
    return [-dt * sum(a[m + 1:]) for m in range(checks)]


@dataclass(frozen=True)
class Series:
    """One quantity kept over the window: `length` values, newest first, named name_0, name_1..."""

    name: str
    source: str        # deck expression sampled after each check
    length: int
    level: bool        # a level (a body's height: starts at its value) or a per-check rate (starts at 0)

    def ref(self, k: int) -> str:
        return f"v_{self.name}_{k}"


@dataclass(frozen=True)
class Window:
    """The deck's settling window of one phase: the series it keeps and the rates it tests."""

    checks: int
    terms: tuple[str, ...]
    series: tuple[Series, ...]
    height_rate: str
    velocity_rate: str
    body_rate: str
    condition: str     # deck expression: 1 when the phase has settled
    helpers: tuple[tuple[str, str], ...] = ()    # values the rates use (name, formula), set in order at each check

    @property
    def names(self) -> list[str]:
        """Every variable of the window's state (a checkpoint records them)."""
        return [f"{s.name}_{k}" for s in self.series for k in range(s.length)]


def running(kind: str, refs: list[str], name: str) -> tuple[list[tuple[str, str]], str]:
    """The largest (kind 'max') or smallest ('min') of refs as a chain of values name_1, name_2,
    ... each a/2 + b/2 +- |a - b|/2 of the one before and the next value (LIGGGHTS 3.8's formulas
    have no two-argument max or min); returns the chain and its last reference. The deck sets
    them one after the other as numbers (as formulas each would evaluate the one before twice)."""
    sign = "+" if kind == "max" else "-"
    helpers, last = [], refs[0]
    for k, ref in enumerate(refs[1:], start=1):
        # one level of parentheses: the LIGGGHTS dialect's immediate variables take no more
        helpers.append((f"{name}_{k}", f"{last}/2+{ref}/2{sign}abs({last}-{ref})/2"))
        last = f"v_{name}_{k}"
    return helpers, last


@dataclass(frozen=True)
class Thresholds:
    """The report's limits (settle section): m/s, m/s^2, m/s."""

    height_rate: float
    velocity_rate: float
    body_rate: float


def window(checks: int, check_dt: float, terms: tuple[str, ...], body_heights: list[str],
           limits: Thresholds) -> Window:
    """The window of a phase whose conditions are ``terms``; ``body_heights`` are the deck
    expressions of the heights of the bodies present. Settled once the window is full, (almost)
    every particle has landed (v_landed) and each condition holds."""
    weights = rate_weights(checks, check_dt)
    height = Series("w_h", "v_height_rate", checks, level=False)
    velocity = Series("w_v", "v_velocity_rate", checks, level=False)
    bodies = ([Series(f"w_b{j}", z, checks + 1, level=True) for j, z in enumerate(body_heights)]
              if BODY in terms else [])

    def fitted(s: Series) -> str:
        return "(" + "+".join(f"{w!r}*{s.ref(m)}" for m, w in enumerate(weights)) + ")"

    helpers: list[tuple[str, str]] = []
    ranges = []
    for s in bodies:    # each body's height range over the window
        refs = [s.ref(k) for k in range(s.length)]
        high, top = running("max", refs, f"{s.name}_hi")
        low, bottom = running("min", refs, f"{s.name}_lo")
        helpers += high + low + [(f"{s.name}_range", f"{top}-{bottom}")]
        ranges.append(f"v_{s.name}_range")
    widest, widest_ref = running("max", ranges, "w_bodies") if ranges else ([], "0")
    helpers += widest

    kept = (height,) + ((velocity,) if VELOCITY in terms else ()) + tuple(bodies)
    body_rate = f"{widest_ref}/{checks * check_dt!r}" if bodies else "0"
    tests = [f"(v_w_count>={checks})", f"(abs(v_w_height_rate)<{limits.height_rate!r})"]
    if VELOCITY in terms:
        tests.append(f"(abs(v_w_velocity_rate)<{limits.velocity_rate!r})")
    if bodies:
        tests.append(f"(v_w_body_rate<{limits.body_rate!r})")
    return Window(checks, terms, kept, fitted(height), fitted(velocity) if VELOCITY in terms else "0", body_rate,
                  "&&".join(["v_landed"] + tests), tuple(helpers))


def cap_key(stage: str, tag: str, section: str) -> str:
    """The configuration key whose value caps a phase (``section``: the compaction's, compact
    or surcharge)."""
    if tag == "drop":
        return "drop.max_time_s"
    if stage.endswith("-compact"):
        return f"{section}.settle_time_s" if tag == "settle" else f"{section}.impact_time_s"
    return {"lwd-plate": "plate.max_time_s", "dcp-cone": "cone.max_time_s", "lwd-load": "load.impact_time_s",
            "dcp-load": "blows.blow_time_s"}.get(stage, f"{stage} cap")


def capped_phases(events: list[dict]) -> list[dict]:
    """The settling phases that ended by their cap, not at rest."""
    return [e for e in events if e.get("reason") == "cap"]


RATE_LABELS = (("height_m_s", "mean height", "m/s"), ("velocity_m_s2", "mean velocity", "m/s^2"),
               ("body_m_s", "body", "m/s"))


def describe_rates(rates: dict | None) -> str:
    """' (rates over the window: ...)' from a phase event's rates; terms a phase does not test
    are recorded as 0 and left out."""
    if not rates:
        return ""
    told = [f"{label} {rates[key]:.3g} {unit}" for key, label, unit in RATE_LABELS if rates.get(key)]
    return f" (rates over the window: {', '.join(told)})" if told else ""
