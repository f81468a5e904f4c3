"""Time-domain simulation of the rubbing rotor: a stateful :class:`Simulator` that
advances in blocks of samples (what the ROS node calls), and :func:`simulate`
(settle, then record; what the CLI and the sweeps call; in :mod:`.runs`). Both use the
same kernel.

Sample k of a run is at exactly ``t = k / sample_rate`` (integer counter), so
blocks of any size join with no gap or overlap. The integrator's main step is
``1 / (sample_rate * steps_per_sample)`` with steps_per_sample chosen so the step
is <= ``max_step``: the step follows the output rate and the contact physics.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from . import frequency
from .blocks import Buffers, SampleBlock, cat, concat_blocks  # noqa: F401 -- SampleBlock API here too
from .contact import hertz_stiffness, law_id
from .faults import onset_samples, with_active
from .faults.inputs import fault_inputs
from .fe import RotorModel, check_mesh
from . import jit
from .kernel import _forces, run_segment
from .modal_tables import build_modal_tables, dense_as_kernel_tables
from .params import apply_overrides, validate
from .propagator import build_tables
from .slots import (GLOB_FRICTION, GLOB_FRICTION_REG, GLOB_LINEAR_STIFFNESS, GLOB_RESTITUTION,
                    GLOB_SIZE, GLOB_VELOCITY_FLOOR, PROBE_CHANNELS,  # noqa: F401
                    STAT_EVENTS, STATS_SIZE)

DEFAULT_MAX_STEP = 1.0e-4      # s; contact episodes last ~1-5 ms at 200-800 rad/s
DEFAULT_LEVELS = 12            # contact onset located to max_step / 2**12 (24 ns at 1e-4 s)
RAMP_SEGMENT_DSPEED = 0.5      # rad/s: linear-part tables are rebuilt after this speed change
RAMP_SEGMENT_MAX = 0.02        # s
TABLE_CACHE_SIZE = 8           # propagation table sets kept (LRU)
# the contact-event log's first room: this many events a turn and point, plus a margin.
# Only a first guess (a call that fills it is repeated with more room, _run_segment)
EVENT_ROOM_PER_TURN = 8
EVENT_ROOM_MARGIN = 64
# Default modal band: modes up to one period per main step (|lambda| <= 2 pi / h) are
# propagated, faster ones replaced by their static response to the inputs. The inputs
# are held linear over a step (ETD2), contact episodes last 1-5 ms (~10-50 steps) and
# the sample rate's Nyquist is pi / h or below: a mode beyond 2 pi / h follows its
# input quasi-statically (docs/performance.md). The 3-element mesh (highest mode
# 44 000 rad/s at h = 1e-4 s) keeps every mode.
KEEP_BAND_PER_STEP = 2 * math.pi
#: how the kernel runs: "jit" (numba's dispatchers, loaded from the disk cache or compiled
#: on the first call) or "python" (the same functions interpreted: no numba import)
ENGINES = ("jit", "python")
#: "auto" interprets a run of at most this many kernel steps while numba is not loaded:
#: ~0.4 s interpreted (~0.7 ms a step at 3 elements) against ~0.9 s CPU to import numba
#: and load the cached kernel (measured, docs/performance.md)
INTERPRET_MAX_STEPS = 600


class DivergenceError(FloatingPointError):
    """The integration left the finite numbers (a state entry inf or NaN): the model was
    driven outside what it describes (e.g. a crack deep enough to make the rotor
    parametrically unstable, a contact far stiffer than the step resolves). Raised by
    :meth:`Simulator.advance` at the kernel call where it happened, and by every
    ``advance`` after it until a finite state is set (``set_state``, ``restore_state``).
    ``t`` is the first sample time with a non-finite output when it was recorded, else the
    end of that call; ``block`` holds the samples of the failed ``advance`` up to there."""

    def __init__(self, message: str, t: float, speed: float, block=None):
        super().__init__(message)
        self.t, self.speed, self.block = t, speed, block


#: the motion label the studies give a run that raised DivergenceError (sweep points)
DIVERGED_LABEL = "diverged"


def steps_per_sample(sample_rate: float, max_step: float) -> int:
    """Kernel steps per output sample: the fewest that keep the step <= ``max_step``."""
    return max(1, math.ceil(1.0 / (sample_rate * max_step) - 1e-9))


def choose_engine(engine: str, steps: int) -> str:
    """``engine`` with "auto" resolved for a run of ``steps`` kernel steps."""
    if engine not in ENGINES + ("auto",):
        raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINES + ('auto',))}")
    if engine != "auto":
        return engine
    return "python" if steps <= INTERPRET_MAX_STEPS and not jit.loaded() else "jit"


class Simulator:
    """The rotor with its contact state, advanced in blocks.

    >>> from rotor_rub_sim.core.params import default_params
    >>> sim = Simulator(default_params(), speed=250.0, sample_rate=10_000.0)
    >>> blk = sim.advance(100)
    >>> len(blk), round(float(blk.t[-1]), 4)
    (100, 0.01)
    """

    def __init__(self, params: dict, speed: float, sample_rate: float = 10_000.0,
                 elements_per_segment: int = 1, max_step: float = DEFAULT_MAX_STEP,
                 levels: int = DEFAULT_LEVELS, record: str = "probes",
                 initial: str = "linear", poincare_phase: float = 0.0,
                 modal: bool = True, keep_band: float | None = None, engine: str = "jit"):
        if engine not in ENGINES:
            raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINES)}")
        self.engine = engine
        if not (sample_rate > 0 and math.isfinite(sample_rate)):
            raise ValueError(f"sample_rate = {sample_rate!r}: must be > 0 (Hz)")
        if not (max_step > 0):
            raise ValueError(f"max_step = {max_step!r}: must be > 0 (s)")
        if speed < 0 or not math.isfinite(speed):
            raise ValueError(f"speed = {speed!r}: must be >= 0 (rad/s)")
        if initial not in ("linear", "rest"):
            raise ValueError(f"initial = {initial!r}: must be 'linear' or 'rest'")
        self.sample_rate = float(sample_rate)
        self.steps_per_sample = steps_per_sample(sample_rate, max_step)
        self.h = 1.0 / (self.sample_rate * self.steps_per_sample)
        self.levels = int(levels)
        # propagation in real modal coordinates (exact; the dense tables where the
        # eigenbasis is not good to round-off); keep_band (rad/s): modes kept (inf: all)
        self.modal = bool(modal)
        self.keep_band = KEEP_BAND_PER_STEP / self.h if keep_band is None else float(keep_band)
        if not self.keep_band > 0:
            raise ValueError(f"keep_band = {keep_band!r}: must be > 0 (rad/s)")
        self._q = None           # the kernel's state (modal coordinates of self._basis)
        self._basis = None       # key of the tables self._q belongs to; None: project z
        self.elements_per_segment = elements_per_segment
        self._record_mode = record
        self.speed = float(speed)
        self.target_speed = float(speed)
        self.ramp_rate = 0.0
        self.sample_index = 0
        self.theta = 0.0
        self.poincare_phase = float(poincare_phase)
        self._next_target = np.array([self.poincare_phase + 2 * np.pi * math.floor(
            (0.0 - self.poincare_phase) / (2 * np.pi) + 1.0)])
        self._step_counter = np.zeros(1, np.int64)
        self.stats = np.zeros(STATS_SIZE, np.int64)   # slots STAT_* (core/slots.py)
        self._tables: dict = {}
        self._seg = None
        self.z = None
        self._configure(validate(params))
        N = 2 * self.model.ndof + 2
        self.z = np.zeros(N)
        self.z[2 * self.model.ndof] = 1.0   # cos(theta), sin(theta) at theta = 0
        if initial == "linear":
            u, v = frequency.steady_state(self.model, self.speed, np.array([0.0]))
            self.z[:self.model.ndof] = u[0]
            self.z[self.model.ndof:2 * self.model.ndof] = v[0]
        self.f = np.zeros(2 * len(self.points) + self.faults.columns)
        self._fdot = np.zeros_like(self.f)
        self.f[2 * len(self.points):] = self.faults.forces(self.z)
        self.cstate = np.zeros((len(self.points), 2))
        self._init_contact_mode()

    # ---- configuration ---------------------------------------------------------------
    def _configure(self, params: dict) -> None:
        """Set the parameters (``params``: as given; the physics sees the faults whose
        onset has come, ``with_active``)."""
        onsets = onset_samples(params, self.sample_rate)
        active = frozenset(g for g, k in onsets.items() if self.sample_index >= k)
        effective = with_active(params, active) if onsets else params
        model = RotorModel.from_params(effective, self.elements_per_segment)  # may raise
        self.params, self._onsets, self._active, self.model = params, onsets, active, model
        self.law = law_id(params["contact"]["law"])
        c = params["contact"]
        coat = c["coating"]
        self.points = c["convex_points"]
        P = len(self.points)
        n = self.model.ndof
        self.pt_int = np.zeros((P, 4), np.int64)
        self.pt_real = np.zeros((P, 3))
        self.input_dofs = []
        for j, cp in enumerate(self.points):
            ix, iy = self.model.disc_dofs(cp["disc"])
            R1 = params["discs"][cp["disc"]]["radius"]
            self.pt_int[j] = (1 if cp["enabled"] else 0, iy, n + iy, n + ix)
            self.pt_real[j] = (cp["clearance"],
                               hertz_stiffness(coat["youngs_modulus"], coat["poisson_ratio"],
                                               coat["youngs_modulus"], coat["poisson_ratio"],
                                               R1, cp["curvature_radius"]), R1)
            self.input_dofs += [ix, iy]
        self.glob = np.zeros(GLOB_SIZE)
        self.glob[GLOB_RESTITUTION] = c["restitution"]
        self.glob[GLOB_FRICTION] = c["friction"]
        self.glob[GLOB_LINEAR_STIFFNESS] = c["linear_stiffness"]
        self.glob[GLOB_VELOCITY_FLOOR] = c["impact_velocity_floor"]
        self.glob[GLOB_FRICTION_REG] = c["friction_regularisation"]
        allowed = f"'probes', 'readings', 'all' or DOF indices in [0, {n - 1}]"
        readings_only = False
        if isinstance(self._record_mode, str) and self._record_mode == "all":
            dofs = np.arange(n)
        elif isinstance(self._record_mode, str) and self._record_mode == "probes":
            dofs = self.model.probe_dofs
        elif isinstance(self._record_mode, str) and self._record_mode == "readings":
            # what the probes read and nothing else (no u, v, probe velocities): half the
            # recorded rows of "probes", for callers that analyse the readings (sweeps)
            dofs = np.zeros(0, np.int64)
            readings_only = True
        elif isinstance(self._record_mode, str):
            raise ValueError(f"record = {self._record_mode!r}: {allowed}")
        else:
            dofs = np.asarray(self._record_mode, dtype=np.int64).ravel()
            if dofs.size == 0 or dofs.min() < 0 or dofs.max() >= n:
                raise ValueError(f"record = {self._record_mode!r}: {allowed}")
        pd = self.model.probe_dofs
        self._n_rec_dofs = len(dofs)
        rows = np.concatenate([dofs, n + dofs, pd] + ([] if readings_only else [n + pd]))
        self.rec_rows = rows.astype(np.int64)
        # the kernel records each distinct row once (the probe rows repeat)
        self._rec_unique, inv = np.unique(self.rec_rows, return_inverse=True)
        self._rec_inverse = inv.astype(np.int64)
        self.faults = fault_inputs(self.model, 2 * P)
        # the kernel's outputs: y, y' of each point, x' of each point, cos/sin theta,
        # the crack element's rows (kernel.run_segment); pt_int/crk_rows as output indices
        N = 2 * n + 2
        self.out_rows = np.concatenate([
            np.array([[iy, iyd] for _, iy, iyd, _ in self.pt_int], np.int64).reshape(-1),
            self.pt_int[:, 3], [N - 2, N - 1], self.faults.crk_rows.reshape(-1)]).astype(np.int64)
        self.kpt_int = self.pt_int.copy()
        self.kpt_int[:, 1] = 2 * np.arange(P)
        self.kpt_int[:, 2] = 2 * np.arange(P) + 1
        self.kpt_int[:, 3] = 2 * P + np.arange(P)
        self.kcrk_rows = (3 * P + 2 + np.arange(8, dtype=np.int64)).reshape(2, 4)
        self._tables.clear()
        self._basis = None
        if self.z is not None:
            self._sync_fault_inputs()

    def _active_at(self, sample_index: int) -> frozenset:
        return frozenset(g for g, k in self._onsets.items() if sample_index >= k)

    def _sync_fault_inputs(self) -> None:
        """Size f and its rate to the current input columns; the fault columns start from
        their explicit value at the current state."""
        mc = 2 * len(self.points)
        m = mc + self.faults.columns
        if self.f.shape[0] != m:
            f, fdot = np.zeros(m), np.zeros(m)
            f[:mc], fdot[:mc] = self.f[:mc], self._fdot[:mc]
            self.f, self._fdot = f, fdot
        self.f[mc:] = self.faults.forces(self.z)
        self._fdot[mc:] = 0.0

    def _next_switch(self) -> int | None:
        """Sample index of the next fault onset after the current one, if any."""
        later = [k for k in self._onsets.values() if k > self.sample_index]
        return min(later) if later else None

    def _init_contact_mode(self) -> None:
        """Start in contact where the initial state already penetrates (impact velocity floored)."""
        for j in range(len(self.points)):
            y = self.z[self.pt_int[j, 1]]
            if self.pt_int[j, 0] and y > self.pt_real[j, 0]:
                self.cstate[j] = (1.0, max(self.z[self.pt_int[j, 2]], self.glob[GLOB_VELOCITY_FLOOR]))

    def set_state(self, u: np.ndarray, v: np.ndarray) -> None:
        """Set displacements u and velocities v (length ndof); contact modes follow from u."""
        n = self.model.ndof
        u = np.asarray(u, float)
        v = np.asarray(v, float)
        if u.shape != (n,) or v.shape != (n,):
            raise ValueError(f"state: u and v must have shape ({n},)")
        self.z[:n] = u
        self.z[n:2 * n] = v
        if not np.isfinite(self.z[2 * n:]).all():
            # the shaft-angle states of a diverged run: from the angle (otherwise left as
            # propagated, which equals this to round-off)
            self.z[2 * n:] = (math.cos(self.theta), math.sin(self.theta))
        self._basis = None
        self.f[:] = 0.0
        self._fdot[:] = 0.0
        self.cstate[:] = 0.0
        self._init_contact_mode()
        _outputs_forces = np.zeros(3 * len(self.points))
        for j in range(len(self.points)):
            _outputs_forces[3 * j:3 * j + 3] = (self.z[self.pt_int[j, 1]], self.z[self.pt_int[j, 2]],
                                                self.z[self.pt_int[j, 3]])
        self._jitted(_forces)(self.law, _outputs_forces, self.pt_int, self.pt_real, self.glob,
                              self.cstate, self.speed, self.f)
        self.f[2 * len(self.points):] = self.faults.forces(self.z)

    # Everything advance() mutates; capture/restore continue a run bit for bit (sweeps
    # carry it from speed to speed and checkpoint it as JSON).
    _STATE_ARRAYS = ("z", "f", "_fdot", "cstate", "_next_target", "_step_counter", "stats")
    _STATE_SCALARS = ("speed", "target_speed", "ramp_rate", "theta")
    #: capture_state keys that may hold None (a sweep stores them as JSON text)
    NULLABLE_STATE_KEYS = ("_seg", "_q", "_basis")

    def capture_state(self) -> dict:
        """The dynamic state as JSON-able values (exact float round trip)."""
        st = {k: np.asarray(getattr(self, k)).tolist() for k in self._STATE_ARRAYS}
        st.update({k: float(getattr(self, k)) for k in self._STATE_SCALARS})
        st["sample_index"] = int(self.sample_index)
        st["_seg"] = None if self._seg is None else [
            x if x is None or isinstance(x, int) else float(x) for x in self._seg]
        # the kernel's own state, so a restore continues bit for bit (not re-projected)
        st["_q"] = None if self._basis is None else self._q.tolist()
        st["_basis"] = None if self._basis is None else [float(x) for x in self._basis]
        return st

    def restore_state(self, state: dict) -> None:
        """Continue from a :meth:`capture_state` state (same model and sample rate)."""
        self.sample_index = int(state["sample_index"])
        if self._onsets and self._active_at(self.sample_index) != self._active:
            self._configure(self.params)   # the faults acting at that sample
        for k in self._STATE_ARRAYS:
            cur = getattr(self, k)
            cur[...] = np.asarray(state[k], dtype=cur.dtype).reshape(cur.shape)
        for k in self._STATE_SCALARS:
            setattr(self, k, float(state[k]))
        seg = state.get("_seg")
        self._seg = None if seg is None else tuple(seg)
        q, basis = state.get("_q"), state.get("_basis")
        self._basis = None if q is None or basis is None else tuple(basis)
        self._q = None if self._basis is None else np.array(q, float)

    def _jitted(self, fn):
        """``fn`` as this simulator runs it: numba's dispatcher, or the Python function."""
        return jit.compiled(fn) if self.engine == "jit" else fn

    def load_kernel(self) -> float:
        """Load the compiled kernel now; return the seconds it took (state unchanged).

        The first kernel call in a process imports numba and loads its on-disk cache
        (~0.9 s CPU, or compiles it once after an install or an edit, ~30 s); this keeps
        that one-off out of the timing of the first block (``simulate`` reports it as
        ``kernel_load_s``). Nothing to do once loaded, or for the ``python`` engine.
        """
        if self.engine == "python" or getattr(self._jitted(run_segment), "signatures", True):
            return 0.0      # interpreted, loaded already, or NUMBA_DISABLE_JIT (plain function)
        t0 = time.perf_counter()
        saved = self.capture_state()
        self.advance(1)
        self.restore_state(saved)
        return time.perf_counter() - t0

    def energy(self) -> float:
        """Mechanical energy (J): kinetic + strain + Hertz potential 2/5 k_h delta^2.5.

        Meaningful for the conservative checks (c_e = 1, no friction, no damping).
        """
        n = self.model.ndof
        u, v = self.z[:n], self.z[n:2 * n]
        e = 0.5 * v @ self.model.M @ v + 0.5 * u @ self.model.K @ u
        for j in range(len(self.points)):
            d = u[self.pt_int[j, 1]] - self.pt_real[j, 0]
            if self.pt_int[j, 0] and d > 0:
                e += 0.4 * self.pt_real[j, 1] * d**2.5
        return float(e)

    def check_update(self, overrides: dict) -> dict:
        """The parameters ``overrides`` would give (ParamError if bad, this mesh included)."""
        new = apply_overrides(self.params, overrides)
        check_mesh(new, self.elements_per_segment)
        return new

    def update_params(self, overrides: dict) -> None:
        """Apply dotted-path overrides atomically (ParamError leaves everything unchanged).
        A fault enabled with an onset_time already past acts from the next sample."""
        new = self.check_update(overrides)
        if all(str(k).startswith("transducers.") for k in overrides):
            self.params = new   # what the probes read, not the rotor: nothing to rebuild
            return
        self._configure(new)
        for j in range(len(self.points)):
            if not self.pt_int[j, 0]:
                self.cstate[j] = 0.0

    def set_speed(self, target: float, ramp_rate: float | None = None) -> None:
        """Go to ``target`` rad/s, at ``ramp_rate`` rad/s^2 (None or 0: at once)."""
        if target < 0 or not math.isfinite(target):
            raise ValueError(f"speed = {target!r}: must be >= 0 (rad/s)")
        if ramp_rate is not None and (ramp_rate < 0 or not math.isfinite(ramp_rate)):
            raise ValueError(f"ramp_rate = {ramp_rate!r}: must be >= 0 (rad/s^2)")
        self.target_speed = float(target)
        self.ramp_rate = float(ramp_rate or 0.0)
        if not self.ramp_rate:
            self.speed = self.target_speed
        self._seg = None

    @property
    def time(self) -> float:
        return self.sample_index / self.sample_rate

    def tables(self, speed: float, accel: float):
        """Kernel tables (modal_tables.ModalTables; dense ones in that interface where the
        modal form is off or not exact) at (speed, accel), from a small LRU cache (ramps
        visit each speed once, steady runs and sweeps revisit a few)."""
        key = (round(speed, 9), round(accel, 9))
        tab = self._tables.pop(key, None)
        if tab is None:
            tab = build_modal_tables(self.model, speed, accel, self.h, self.levels,
                                     self.input_dofs, self.faults.loads, self.out_rows,
                                     self.keep_band) if self.modal else None
            if tab is None:
                tab = dense_as_kernel_tables(
                    build_tables(self.model, speed, accel, self.h, self.levels,
                                 self.input_dofs, self.faults.loads), self.out_rows)
            tab = replace(tab, Crec=np.ascontiguousarray(tab.T[self._rec_unique]),
                          Drec=np.ascontiguousarray(tab.R[self._rec_unique]))
        self._tables[key] = tab          # most recently used last
        while len(self._tables) > TABLE_CACHE_SIZE:
            self._tables.pop(next(iter(self._tables)))
        return tab

    @staticmethod
    def _table_key(speed: float, accel: float) -> tuple:
        return (round(speed, 9), round(accel, 9))

    # ---- stepping --------------------------------------------------------------------
    # A speed segment is a stretch of constant acceleration: (first sample index, shaft
    # angle, speed, accel, last sample index or None). Angles and times inside it are
    # computed from integer sample offsets, so results do not depend on block sizes.
    def _new_segment(self) -> None:
        k0 = self.sample_index
        gap = self.target_speed - self.speed
        if self.ramp_rate == 0.0 or gap == 0.0:
            self._seg = (k0, self.theta, self.speed, 0.0, None)
            return
        accel = math.copysign(self.ramp_rate, gap)
        t_reach = abs(gap) / self.ramp_rate
        t_seg = min(RAMP_SEGMENT_MAX, RAMP_SEGMENT_DSPEED / self.ramp_rate)
        k_seg = max(1, int(round(t_seg * self.sample_rate)))
        k_reach = max(1, int(math.ceil(t_reach * self.sample_rate - 1e-9)))
        if k_reach <= k_seg:
            # last piece of the ramp: end exactly at the target on the sample grid
            accel = gap / (k_reach / self.sample_rate)
            k_seg = k_reach
        self._seg = (k0, self.theta, self.speed, accel, k0 + k_seg)

    def _seg_state(self, k: int) -> tuple[float, float]:
        """Shaft angle and speed at sample index k of the current segment."""
        k0, th0, w0, a, _ = self._seg
        T = (k - k0) / self.sample_rate
        return th0 + w0 * T + 0.5 * a * T * T, w0 + a * T

    def advance(self, n_samples: int, record: bool = True, max_poincare: int | None = None,
                *, piece: int | None = None, progress=None) -> SampleBlock:
        """Advance by ``n_samples`` samples; return what was recorded (empty arrays if not).

        In speed segments (constant acceleration, :meth:`_new_segment`): each is one
        kernel call (:meth:`_run_segment`) writing into the block's buffers. ``piece``:
        at most that many samples per kernel call (the kernel holds the GIL: Ctrl-C and
        ``progress(done, n_samples)`` land between calls); the samples do not depend on
        it, and the block is filled in place (no joining of per-piece blocks)."""
        n_samples = int(n_samples)
        if n_samples < 0:
            raise ValueError(f"n_samples = {n_samples}: must be >= 0")
        if piece is not None and piece < 1:
            raise ValueError(f"piece = {piece!r}: must be >= 1 sample")
        if not np.isfinite(self.z).all():
            raise DivergenceError(
                f"simulation diverged earlier (state not finite at t = {self.time:.6g} s); "
                "set a finite state (set_state, restore_state) to continue",
                self.time, self.speed)
        buf = self._buffers(n_samples, record, max_poincare)
        left = n_samples
        while left > 0:
            chunk = left if piece is None else min(left, piece)
            left -= chunk
            while chunk > 0:
                if self._seg is None or (self._seg[4] is not None
                                         and self.sample_index >= self._seg[4]):
                    self._new_segment()
                if self._onsets and self._active_at(self.sample_index) != self._active:
                    self._configure(self.params)   # a fault's onset: exact at this sample
                start = self.sample_index
                chunk -= self._run_segment(buf, chunk)
                if not np.isfinite(self.z).all():   # ~1 us a call: cheap next to the kernel
                    raise self._divergence(buf, n_samples - left - chunk, start)
                if buf.n_pc >= len(buf.pc_t) and record:
                    self._resync_target()
            if not record:
                self._resync_target()
            if progress is not None:
                progress(n_samples - left, n_samples)
        return self._block(buf, n_samples)

    def _divergence(self, buf: Buffers, done: int, start: int) -> DivergenceError:
        """The error of a kernel call (from sample ``start``) that left a non-finite state;
        ``done`` samples of the advance are in ``buf``."""
        block = self._block(buf, done)
        t, peak = self.sample_index / self.sample_rate, ""   # unrecorded: the call's end
        finite = np.isfinite(block.probes).all(axis=1)
        bad = ~finite | ~np.isfinite(block.u).all(axis=1)
        if bad.any():
            t = float(block.t[np.argmax(bad)])
        if finite.any():
            largest = float(np.abs(block.probes[finite]).max())
            peak = f"; largest finite probe reading {largest * 1e3:.4g} mm"
        return DivergenceError(
            f"simulation diverged: the state is not finite at t = {t:.6g} s (speed "
            f"{self.speed:.6g} rad/s; the kernel call from t = {start / self.sample_rate:.6g} s)"
            f"{peak}. The model was driven outside what it describes (a growing response: "
            "e.g. a crack or a cross coupling past its stability limit, or a contact too "
            "stiff for max_step); its samples from there on are not usable", t, self.speed,
            block)

    def _buffers(self, n_samples: int, record: bool, max_poincare: int | None) -> Buffers:
        """Output buffers of one advance: sized for every sample and for the Poincare
        crossings (at most ``max_poincare``) and contact events the speeds can give (none
        if not recording); the events' room follows the turns, whatever max_poincare caps."""
        N, P = self.z.shape[0], len(self.points)
        cap = n_samples if record else 0
        dur = n_samples / self.sample_rate
        n_rev = int(
            (max(self.speed, self.target_speed) + self.ramp_rate * dur) * dur / (2 * np.pi)) + 4
        n_pc_max = (n_rev if max_poincare is None else max_poincare) if record else 0
        # every per-sample array of the advance in one allocation: a fresh 4 KiB page costs
        # ~2 us to fault in on this VM (0.1 us a sample over the separate arrays), while an
        # allocation of >= 4 MiB is given huge pages (NumPy madvises them)
        R, nch = len(self.rec_rows), len(self.rec_rows) - 2 * self._n_rec_dofs
        widths = (R, 2 * P, P, 8, nch - 8)
        arena = np.empty(cap * sum(widths))
        parts, at = [], 0
        for w in widths:
            parts.append(arena[at:at + cap * w].reshape(cap, w))
            at += cap * w
        rec, rec_force, rec_flag, probes, probe_velocities = parts
        return Buffers(record, rec, rec_force, rec_flag, np.empty((n_pc_max, N)),
                       np.empty(n_pc_max),
                       np.empty((EVENT_ROOM_PER_TURN * (n_rev + 4) * P + EVENT_ROOM_MARGIN, 5))
                       if record
                       else np.empty((0, 5)), probes=probes,
                       probe_velocities=probe_velocities)

    def _run_segment(self, buf: Buffers, left: int) -> int:
        """Up to ``left`` samples within the current speed segment (one kernel call);
        the shaft angle, speed and keyphasor marks follow in closed form. Returns the
        number of samples advanced."""
        k0, th0, w0, accel, k_end = self._seg
        k = left if k_end is None else min(left, k_end - self.sample_index)
        switch = self._next_switch() if self._onsets else None
        if switch is not None:   # stop at the next fault onset
            k = min(k, switch - self.sample_index)
        n_seg = (k_end - k0) if k_end is not None else 0
        w_tab = w0 + 0.5 * accel * n_seg / self.sample_rate
        tab = self.tables(w_tab, accel)
        key = self._table_key(w_tab, accel)
        if self.sample_index == k0:
            # the shaft-angle states start each segment exactly
            self.z[-2] = math.cos(th0)
            self.z[-1] = math.sin(th0)
            self._basis = None
        if self._basis != key:
            # into this segment's coordinates (the dropped modes of a truncated basis
            # are in R f: quasi-static)
            self._q = self.z.copy() if not tab.modal else tab.Tinv @ (self.z - tab.R @ self.f)
            self._basis = key
        # what the kernel call mutates, kept so that a call whose contact events overflow
        # the log can be repeated bit for bit with more room (2 us; only when recording)
        mutated = (self._q, self.f, self.cstate, self._next_target, self.stats,
                   self._step_counter, self._fdot)
        before = [a.copy() for a in mutated] if buf.record else None
        counts, events0 = (buf.n_rec, buf.n_pc, buf.n_ev), self.stats[STAT_EVENTS]
        while True:
            buf.n_rec, buf.n_pc, buf.n_ev = self._jitted(run_segment)(
                self.law, (self.sample_index - k0) * self.steps_per_sample,
                k * self.steps_per_sample, self.steps_per_sample, self.levels, self.h,
                self._q, self.f, self.cstate, k0 / self.sample_rate, th0, w0, accel,
                self._next_target, tab.modal, tab.Pb, tab.GdT, tab.G1T, tab.C, tab.D,
                tab.CG1, self.kpt_int, self.pt_real, self.glob, tab.Crec, tab.Drec,
                self._rec_inverse, tab.T, tab.R, buf.rec, buf.rec_force, buf.rec_flag,
                buf.n_rec, buf.pc_buf, buf.pc_t, buf.n_pc, buf.ev_buf, buf.n_ev, self.stats,
                self._step_counter, self._fdot, self.faults.flt_int, self.faults.mis_par,
                self.kcrk_rows, self.faults.crk_par)
            if before is None:
                break
            n_events = int(self.stats[STAT_EVENTS] - events0)
            if buf.n_ev - counts[2] == n_events:   # every event of the call logged
                break
            for a, b in zip(mutated, before):
                a[...] = b
            buf.n_rec, buf.n_pc, buf.n_ev = counts
            room = max(2 * len(buf.ev_buf), counts[2] + n_events)
            buf.ev_buf = np.concatenate([buf.ev_buf[:counts[2]],
                                         np.empty((room - counts[2], 5))])
        if tab.modal:    # the physical state (same shapes every call: the same bits)
            np.dot(tab.T, self._q, out=self.z)
            if tab.truncated:
                self.z += tab.R @ self.f
        else:
            self.z[:] = self._q
        th_k, w_k = self._seg_state(self.sample_index + np.arange(1, k + 1))
        if buf.record:
            buf.theta.append(th_k)
            buf.speed.append(w_k)
            buf.accel.append(np.full(k, accel))
        buf.keys.append(self._keyphasor_times(self.sample_index, k))
        self.sample_index += k
        self.theta, self.speed = float(th_k[-1]), float(w_k[-1])
        if k_end is not None and self.sample_index >= k_end and accel != 0.0 \
                and abs(self.speed - self.target_speed) < 1e-9:
            self.speed = self.target_speed
            self._seg = None
        return k

    def _block(self, buf: Buffers, n_samples: int) -> SampleBlock:
        """The SampleBlock of the last ``n_samples`` samples from the filled buffers."""
        n_rec, nr = buf.n_rec, self._n_rec_dofs
        t = (self.sample_index - n_samples + np.arange(1, n_samples + 1)) / self.sample_rate
        rec = buf.rec
        # the probe channels contiguous: every consumer reads them column-wise, and a
        # reduction over a strided view of the wide buffer is ~10x slower than the copy
        probes, velocities = buf.probes[:n_rec], buf.probe_velocities[:n_rec]
        np.copyto(probes, rec[:n_rec, 2 * nr:2 * nr + 8])
        np.copyto(velocities, rec[:n_rec, 2 * nr + 8:])
        return SampleBlock(
            t=t[:n_rec] if buf.record else np.zeros(0), theta=cat(buf.theta),
            speed=cat(buf.speed), u=rec[:n_rec, :nr], v=rec[:n_rec, nr:2 * nr],
            probes=probes, probe_velocities=velocities,
            normal=buf.rec_force[:n_rec, 0::2], friction=buf.rec_force[:n_rec, 1::2],
            contact=buf.rec_flag[:n_rec].astype(bool), poincare_t=buf.pc_t[:buf.n_pc].copy(),
            poincare_z=buf.pc_buf[:buf.n_pc].copy(), keyphasor=cat(buf.keys),
            events=buf.ev_buf[:buf.n_ev].copy(), accel=cat(buf.accel))

    def _resync_target(self) -> None:
        k = math.floor((self.theta - self.poincare_phase) / (2 * np.pi)) + 1
        self._next_target[0] = self.poincare_phase + 2 * np.pi * k

    def _keyphasor_times(self, k_start: int, k: int) -> np.ndarray:
        """Times in (t_k_start, t_k_start + k) where the shaft angle passes 2 pi n."""
        k0, th0, w0, a, _ = self._seg
        th_a, _ = self._seg_state(k_start)
        th_b, _ = self._seg_state(k_start + k)
        ns = np.arange(math.floor(th_a / (2 * np.pi)) + 1, math.floor(th_b / (2 * np.pi)) + 1)
        if len(ns) == 0:
            return np.zeros(0)
        d = 2 * np.pi * ns - th0
        disc = np.sqrt(np.maximum(w0**2 + 2 * a * d, 0.0))
        return k0 / self.sample_rate + 2 * d / (w0 + disc)
