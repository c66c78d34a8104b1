"""One process runner: every child in its own process group, and no child outlives its use.

The OMPL planning jobs (``seeders.ompl.jobs``), the ``processes`` executor
(``framework.experiment.executors``) and ``tripod bench`` start their children through this
module. A child is a *group*: its leader is the process started here, and whatever the leader
starts without a session of its own belongs to the same group, so one ``killpg`` reaches all of
it.

- ``spawn(cmd, ...)`` is ``subprocess.Popen`` with ``start_new_session=True``;
  ``adopt(pid, wait)`` registers a child started otherwise (a ``multiprocessing`` process,
  which calls ``own_group()`` first thing).
- ``stop(group)`` sends SIGTERM to the group, waits ``grace`` seconds for the leader, then
  sends SIGKILL to the group, so a leader with children of its own (an executor's child
  running OMPL jobs) can stop them before it goes. Callers stop their children in ``finally``:
  an exception (the serial executor's SIGALRM job timeout, ``KeyboardInterrupt``) leaves none
  behind.
- While any child is live, the main thread's SIGTERM handler is ``_on_sigterm``: it stops
  every live group, then raises ``Terminated`` (a ``SystemExit`` with code 143, so ``finally``
  blocks run and ``except Exception`` does not swallow it), or calls the handler it replaced.
  The previous handler is back once the last child is gone.
- A signal that arrives while a child is being started (between ``fork`` and its
  registration) is held back until the child is registered (``spawning()`` tells other
  handlers, e.g. the executor's alarm, to wait a moment).
- ``die_with_parent(ppid)``, called in a child, asks Linux to SIGKILL the child when its parent
  dies, which covers even a ``kill -9`` of the parent.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator

GRACE = 2.0  # seconds between SIGTERM and SIGKILL of a group


class Terminated(SystemExit):
    """Raised in the parent by SIGTERM once its children are stopped (exit code 143)."""

    def __init__(self) -> None:
        super().__init__(128 + signal.SIGTERM)


class Group:
    """A live child process group: the leader's pid and how to wait for the leader."""

    def __init__(self, pid: int, wait: Callable[[float | None], bool]) -> None:
        self.pid = int(pid)
        self._wait = wait

    def wait(self, timeout: float | None) -> bool:
        """Wait up to ``timeout`` seconds for the leader to end; True when it has."""
        return bool(self._wait(timeout))

    def signal(self, sig: int) -> None:
        """``sig`` to the whole group (to the leader alone while it has no group yet)."""
        try:
            os.killpg(self.pid, sig)
        except ProcessLookupError:  # no group of that id: gone, or not its own group yet
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, sig)
        except PermissionError:  # the id now names someone else's group: the leader is gone
            pass

    def __repr__(self) -> str:
        return f"Group(pid={self.pid})"


_LIVE: dict[int, Group] = {}
_LOCK = threading.RLock()
_STATE: dict = {"spawning": 0, "pending": None, "previous": None, "installed": False}


def live() -> list[Group]:
    """The groups started here and not yet stopped or ended."""
    with _LOCK:
        return list(_LIVE.values())


def spawning() -> bool:
    """True while the main thread starts a child; a signal handler that would raise should
    wait (re-arm itself) until the child is registered."""
    return _STATE["spawning"] > 0


def own_group() -> None:
    """In a child: become the leader of a new process group (no-op if already one)."""
    if os.getpgrp() != os.getpid():
        os.setpgid(0, 0)


def die_with_parent(parent_pid: int | None = None) -> None:
    """In a child: SIGKILL me when my parent dies (Linux ``PR_SET_PDEATHSIG``), and leave now
    if the parent ``parent_pid`` is already gone."""
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    if parent_pid is not None and os.getppid() != int(parent_pid):
        os._exit(1)


def _popen_wait(proc: subprocess.Popen) -> Callable[[float | None], bool]:
    def wait(timeout: float | None) -> bool:
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return False
        return True

    return wait


def spawn(cmd: list[str], **popen_kwargs) -> subprocess.Popen:
    """``subprocess.Popen(cmd, **popen_kwargs)`` in a new session, registered as live."""
    popen_kwargs["start_new_session"] = True
    with _starting():
        proc = subprocess.Popen(cmd, **popen_kwargs)
        _register(Group(proc.pid, _popen_wait(proc)))
    return proc


def adopt(pid: int, wait: Callable[[float | None], bool]) -> Group:
    """Register a child started elsewhere (it calls ``own_group()`` itself)."""
    group = Group(pid, wait)
    with _starting():
        _register(group)
    return group


@contextlib.contextmanager
def starting() -> Iterator[None]:
    """Hold SIGTERM back while a child is started and then ``adopt``-ed."""
    with _starting():
        yield


def stop(child: subprocess.Popen | Group | int, grace: float = GRACE) -> None:
    """SIGTERM to the child's group, up to ``grace`` s for the leader, SIGKILL to the group."""
    group = _lookup(child)
    if group is None:
        return
    try:
        if not group.wait(0):
            group.signal(signal.SIGTERM)
            if not group.wait(grace):
                group.signal(signal.SIGKILL)
                group.wait(5.0)
        group.signal(signal.SIGKILL)  # whatever of the group is left
    finally:
        _unregister(group)


def stop_all(grace: float = GRACE) -> None:
    """Stop every live group: SIGTERM to all first, so they wind down at the same time."""
    groups = live()
    for g in groups:
        if not g.wait(0):
            g.signal(signal.SIGTERM)
    deadline = time.monotonic() + grace
    for g in groups:
        g.wait(max(0.0, deadline - time.monotonic()))
    for g in groups:
        stop(g, grace=0.0)


def run(cmd: list[str], timeout: float | None = None, **popen_kwargs) -> subprocess.CompletedProcess:
    """``subprocess.run(cmd, capture_output=True, text=True, timeout=...)`` whose timeout, or any
    exception, stops the whole group (raises ``subprocess.TimeoutExpired`` on timeout)."""
    popen_kwargs.setdefault("stdout", subprocess.PIPE)
    popen_kwargs.setdefault("stderr", subprocess.PIPE)
    popen_kwargs.setdefault("text", True)
    proc = spawn(cmd, **popen_kwargs)
    try:
        out, err = proc.communicate(timeout=timeout)
    finally:
        stop(proc, grace=0.0)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


# --- the registry and the SIGTERM handler -------------------------------------------------------


def _lookup(child) -> Group | None:
    pid = child if isinstance(child, int) else child.pid
    with _LOCK:
        return _LIVE.get(int(pid))


@contextlib.contextmanager
def _starting() -> Iterator[None]:
    # only the main thread runs signal handlers, so only its starts hold SIGTERM back
    main = _main_thread()
    _install()
    with _LOCK:
        _STATE["spawning"] += main
    try:
        yield
    finally:
        with _LOCK:
            _STATE["spawning"] -= main
            pending = _STATE["pending"] if _STATE["spawning"] == 0 else None
            if pending is not None:
                _STATE["pending"] = None
        if pending is not None:
            _on_sigterm(*pending)
        if not live():
            _uninstall()


def _register(group: Group) -> None:
    with _LOCK:
        _LIVE[group.pid] = group


def _unregister(group: Group) -> None:
    with _LOCK:
        _LIVE.pop(group.pid, None)
        empty = not _LIVE and _STATE["spawning"] == 0
    if empty:
        _uninstall()


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _install() -> None:
    if _STATE["installed"] or not _main_thread():
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is signal.SIG_IGN:
        return  # this process ignores SIGTERM: so do its children's fates
    _STATE["previous"] = previous
    signal.signal(signal.SIGTERM, _on_sigterm)
    _STATE["installed"] = True


def _uninstall() -> None:
    if not _STATE["installed"] or not _main_thread():
        return
    with contextlib.suppress(TypeError, ValueError):
        signal.signal(signal.SIGTERM, _STATE["previous"] or signal.SIG_DFL)
    _STATE["installed"] = False
    _STATE["previous"] = None


def _on_sigterm(signum, frame) -> None:
    if spawning():
        _STATE["pending"] = (signum, frame)
        return
    previous = _STATE["previous"]
    stop_all()
    _uninstall()
    if callable(previous) and previous is not _on_sigterm:
        previous(signum, frame)
        return
    raise Terminated()
