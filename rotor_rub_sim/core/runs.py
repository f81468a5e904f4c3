"""One-shot runs on a :class:`~rotor_rub_sim.core.simulator.Simulator`: :func:`simulate`
(settle, then record, at constant speed; what the CLI, the sweeps and the datasets
call), its :class:`SimulationResult`, and :func:`advance_in_pieces` (long runs in kernel
calls of :data:`PIECE_SAMPLES`, so Ctrl-C and progress land between them).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .blocks import SampleBlock
from .fe import RotorModel
from .params import DISC_NAMES, apply_overrides, validate
from .simulator import DEFAULT_MAX_STEP, Simulator, choose_engine, steps_per_sample
from .slots import STAT_EVENTS, STAT_FP_FAILURES


@dataclass
class SimulationResult:
    """Recorded part of a :func:`simulate` run plus its summary."""

    block: SampleBlock
    params: dict
    speed: float
    revolutions: float
    settle_revolutions: float
    sample_rate: float
    wall_time_s: float
    model: RotorModel
    stats: np.ndarray
    step: float
    kernel_load_s: float = 0.0   # one-off per process, not in wall_time_s
    engine: str = "jit"          # how the kernel ran (Simulator.engine)

    @property
    def simulated_time_s(self) -> float:
        return (self.revolutions + self.settle_revolutions) * 2 * np.pi / self.speed

    @property
    def realtime_factor(self) -> float:
        return self.simulated_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    def poincare(self, disc: str) -> tuple[np.ndarray, np.ndarray]:
        """Poincare y (m) and y' (m/s) of a disc at the shaft phase."""
        _, iy = self.model.disc_dofs(disc)
        n = self.model.ndof
        z = self.block.poincare_z
        return z[:, iy], z[:, n + iy]

    def contact_summary(self) -> list[dict]:
        b = self.block
        out = []
        for j, cp in enumerate(self.params["contact"]["convex_points"]):
            fn = b.normal[:, j]
            onsets = b.events[(b.events[:, 1] == j) & (b.events[:, 2] == 1)] if len(b.events) \
                else np.zeros((0, 5))
            out.append({"point": j + 1, "disc": cp["disc"], "enabled": cp["enabled"],
                        "peak_force": float(fn.max()) if len(fn) else 0.0,
                        "mean_force": float(fn.mean()) if len(fn) else 0.0,
                        "contact_fraction": float(b.contact[:, j].mean()) if len(fn) else 0.0,
                        "impacts": int(len(onsets)),
                        "mean_impact_velocity": float(onsets[:, 3].mean()) if len(onsets) else 0.0})
        return out

    def summary(self) -> dict:
        """The CLI's JSON contract (extend, don't change)."""
        discs = {}
        for name in DISC_NAMES:
            y, yd = self.poincare(name)
            discs[name] = {"poincare_y": y.tolist(), "poincare_ydot": yd.tolist()}
        return {"speed": self.speed, "revolutions": self.revolutions,
                "settle_revolutions": self.settle_revolutions, "sample_rate": self.sample_rate,
                "discs": discs, "contacts": self.contact_summary(),
                "wall_time_s": self.wall_time_s, "realtime_factor": self.realtime_factor,
                "kernel_load_s": self.kernel_load_s,
                "integrator": {"engine": self.engine, "step_s": self.step,
                               "events": int(self.stats[STAT_EVENTS]),
                               "fixed_point_failures": int(self.stats[STAT_FP_FAILURES])}}


PIECE_SAMPLES = 5_000  # samples per kernel call of a long run (~0.03 s wall at 10 kHz)


def advance_in_pieces(sim: "Simulator", n_samples: int, record: bool = True,
                      progress=None) -> SampleBlock | None:
    """``sim.advance(n_samples, record)`` in kernel calls of at most PIECE_SAMPLES
    samples: the numba kernel holds the GIL, so a KeyboardInterrupt (Ctrl-C) and
    ``progress(done, total)`` only come between calls. Same samples as one call
    (tested); returns the block when recording, else None."""
    n_samples = int(n_samples)
    block = sim.advance(n_samples, record=record, piece=PIECE_SAMPLES, progress=progress)
    if n_samples == 0 and progress is not None:
        progress(0, 0)
    return block if record else None


def simulate(params: dict, speed: float, settle_revolutions: float = 100,
             revolutions: float = 50, sample_rate: float = 10_000.0, *,
             overrides: dict | None = None, elements_per_segment: int = 1,
             max_step: float = DEFAULT_MAX_STEP, record: str = "probes",
             initial: str = "linear", poincare_phase: float = 0.0,
             simulator: Simulator | None = None, progress=None,
             keep_band: float | None = None, engine: str = "auto") -> SimulationResult:
    """Settle for ``settle_revolutions`` then record ``revolutions`` at constant ``speed``.

    ``simulator``: continue from an existing state (run-up / coast-down sweeps), its
    speed is set to ``speed`` at once. ``progress(stage, done, total)`` (stage
    ``"settle"`` / ``"record"``, samples) is called between kernel calls. ``keep_band``
    (rad/s): modes kept (None: 2 pi / step). ``engine``: "jit", "python" or "auto"
    (a short run is interpreted while numba is not loaded yet: the same kernel, no
    import and cache load; :func:`simulator.choose_engine`); not used with ``simulator``.
    """
    if speed <= 0:
        raise ValueError(f"speed = {speed!r}: must be > 0 rad/s for a steady-state run")
    if settle_revolutions < 0 or revolutions <= 0:
        raise ValueError("settle_revolutions must be >= 0 and revolutions > 0")
    if simulator is not None and not overrides and params == simulator.params:
        p = simulator.params   # validated when the simulator was made (sweeps: every point)
    else:
        p = apply_overrides(params, overrides) if overrides else validate(params)
        if simulator is not None and p != simulator.params:
            # it would run the simulator's own model and report these params as its own
            raise ValueError(
                "params (with overrides): differ from the given simulator's, which runs "
                "the model it was made with; pass simulator.params, or make a new "
                "Simulator for these params")
    rate = float(sample_rate) if simulator is None else simulator.sample_rate
    rev_samples = 2 * np.pi / speed * rate
    settle = int(round(settle_revolutions * rev_samples))
    recorded = int(math.ceil(revolutions * rev_samples))
    # resolved (and a bad name refused) with or without ``simulator``
    chosen = choose_engine(engine, (settle + recorded) * steps_per_sample(rate, max_step))
    wall0 = time.perf_counter()
    if simulator is None:
        sim = Simulator(p, speed, sample_rate, elements_per_segment, max_step,
                        record=record, initial=initial, poincare_phase=poincare_phase,
                        keep_band=keep_band, engine=chosen)
    else:
        sim = simulator
        sim.set_speed(speed)
    wall = time.perf_counter() - wall0   # model, modes, tables: part of the run
    # the first compiled kernel call in a process loads it (~0.9 s CPU): not part of the
    # run's timing; once loaded (sweeps call simulate per speed) there is nothing to do
    load = sim.load_kernel()
    wall0 = time.perf_counter()
    report = (lambda stage: (lambda d, n: progress(stage, d, n))) if progress else (lambda _: None)
    advance_in_pieces(sim, settle, record=False, progress=report("settle"))
    block = advance_in_pieces(sim, recorded,
                              progress=report("record"))
    wall += time.perf_counter() - wall0
    return SimulationResult(block, p, speed, revolutions, settle_revolutions, sim.sample_rate,
                            wall, sim.model, sim.stats.copy(), sim.h, load, sim.engine)
