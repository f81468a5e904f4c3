"""Where sweep points run: in this process, a process pool or a Dask cluster.

An executor has ``submit(fn, *args) -> future`` and ``shutdown()``; :func:`wait_first`
waits for any of a set of either kind of future. A new executor: one class here and
one branch in :func:`make_executor`.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import time

from rotor_rub_sim.core.params import ParamError


class _SerialExecutor:
    """Runs tasks in this process at submit time (workers=1)."""

    def submit(self, fn, *args):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:   # noqa: BLE001 -- delivered through the future
            fut.set_exception(exc)
        return fut

    def shutdown(self):
        pass


class _PoolExecutor:
    def __init__(self, workers: int):
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        self.pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def shutdown(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class _DaskExecutor:
    def __init__(self, scheduler=None, client=None):
        from distributed import Client
        self.own = client is None
        self.client = client if client is not None else Client(scheduler)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def shutdown(self):
        if self.own:
            self.client.close()


def wait_first(futs: set):
    if futs and not isinstance(next(iter(futs)), cf.Future):
        from distributed import wait
        done, _ = wait(list(futs), return_when="FIRST_COMPLETED")
        return set(done)
    done, _ = cf.wait(futs, return_when=cf.FIRST_COMPLETED)
    return done


def make_executor(workers, scheduler, client):
    if client is not None or scheduler:
        return _DaskExecutor(scheduler, client)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ParamError("--workers", workers, "must be >= 1")
    return _SerialExecutor() if workers == 1 else _PoolExecutor(workers)
