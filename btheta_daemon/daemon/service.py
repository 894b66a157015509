"""`btheta run`: the long-lived service systemd starts, answering the control socket.

It listens on the control socket, tells systemd READY=1 and pings its watchdog from a timer,
and runs cleaning runs one at a time: a run starts on `btheta start` (or at once with
`--now`, and then the service exits when the run ends). Between runs the robot is left in
Passive, charging on its dock. SIGTERM / SIGINT end the current run cleanly (wheels stopped,
stream stopped, robot back in Passive, log closed) and then the service.
"""

from __future__ import annotations

import asyncio
import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any

import structlog

from btheta_daemon.config import Config
from btheta_daemon.daemon.checkpoint import (
    checkpoint_for_run,
    has_resumable,
    resume_metadata,
)
from btheta_daemon.daemon.control import ControlRequest, ControlServer
from btheta_daemon.daemon.errors import DaemonError
from btheta_daemon.daemon.notify import Notifier, watchdog_interval
from btheta_daemon.daemon.outcome import checkpoint_status, fault_mode
from btheta_daemon.daemon.runner import Daemon, RunResult
from btheta_daemon.daemon.session import build_daemon, new_run_id, open_log
from btheta_daemon.transport.base import Transport

log = structlog.get_logger(__name__)

TransportFactory = Callable[[], Transport]


class Service:
    """The control handler and the run loop of `btheta run`."""

    def __init__(self, config: Config, transport_factory: TransportFactory, *,
                 notifier: Notifier, socket: Path | None = None, log_dir: Path | None = None,
                 start_now: bool = False) -> None:
        self.config = config
        self._transport_factory = transport_factory
        self.notifier = notifier
        self.socket = socket or config.paths.socket
        self.log_dir = log_dir or config.paths.log_dir
        self.start_now = start_now
        self.daemon: Daemon | None = None
        self.last: RunResult | None = None
        self._run_task: asyncio.Task[RunResult] | None = None
        self._start = asyncio.Event()
        self._quit: asyncio.Future[str] | None = None
        self._watchdog: asyncio.TimerHandle | None = None

    # --- ControlHandler ------------------------------------------------------------
    async def handle(self, request: ControlRequest) -> dict[str, object]:
        cmd, daemon = request.cmd, self.daemon
        if cmd == "status":
            return self.status()
        if cmd == "start":
            if daemon is not None:
                raise DaemonError(f"a run is already in progress ({daemon.run_id})")
            self._start.set()
            return {"message": "starting a run"}
        if daemon is None:
            raise DaemonError(f"no run in progress; `btheta start` first ({cmd} refused)")
        if cmd == "stop":
            daemon.request_stop(f"btheta stop: {request.reason or 'requested'}")
            return {"message": "stopping the run", "run_id": daemon.run_id}
        if cmd == "pause":
            daemon.pause()
            return {"message": "paused: wheels held at 0", "run_id": daemon.run_id}
        daemon.resume()
        return {"message": "resumed", "run_id": daemon.run_id}

    def status(self) -> dict[str, object]:
        if self.daemon is not None:
            return self.daemon.status()
        result: dict[str, object] = {"state": "idle", "mode": "waiting for btheta start"}
        if self.last is not None:
            result["last_run"] = {"run_id": self.last.run_id, "reason": self.last.reason,
                                  "finished": self.last.finished,
                                  "duration_s": round(self.last.duration, 1)}
            mode = fault_mode(self.last.reason)
            if mode is not None:
                result["mode"] = mode
        return result

    # --- the service -----------------------------------------------------------
    async def serve(self) -> int:
        loop = asyncio.get_running_loop()
        self._quit = loop.create_future()
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.add_signal_handler(sig, self.shutdown, sig.name)
        server = ControlServer(self.socket, self)
        try:
            await server.start()
            self.notifier.ready()
            self._arm_watchdog()
            if self.start_now or has_resumable(self.config.paths.state_dir):
                self._start.set()  # a killed run resumes at once, as systemd restarted us
            while True:
                if not await self._wait_start():
                    break
                await self._one_run()
                if self.start_now:
                    break
        finally:
            for sig in (signal.SIGTERM, signal.SIGINT):
                loop.remove_signal_handler(sig)
            if self._watchdog is not None:
                self._watchdog.cancel()
            self.notifier.stopping()
            await server.close()
        return 0 if self.last is None or self.last.finished or not self.start_now else 1

    def shutdown(self, reason: str) -> None:
        """SIGTERM / SIGINT: stop the run (if any) cleanly, then leave."""
        log.info("shutdown requested", reason=reason)
        if self.daemon is not None:
            self.daemon.request_stop(reason)
        if self._quit is not None and not self._quit.done():
            self._quit.set_result(reason)

    async def _wait_start(self) -> bool:
        assert self._quit is not None
        if self._quit.done():
            return False
        waiter: asyncio.Future[object] = asyncio.create_task(self._start.wait(),
                                                             name="btheta-wait-start")
        quit_: asyncio.Future[object] = self._quit  # type: ignore[assignment]
        try:
            await asyncio.wait({waiter, quit_}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            waiter.cancel("no longer waiting")
            await asyncio.gather(waiter, return_exceptions=True)
        self._start.clear()
        return not self._quit.done()

    async def _one_run(self) -> None:
        # A killed run's checkpoint (daemon/checkpoint.py) is resumed: same run id, a new
        # log file; every planner step of this run is checkpointed in paths.state_dir.
        store, resume = checkpoint_for_run(self.config.paths.state_dir)
        run_id = resume.run_id if resume is not None else new_run_id()
        name = run_id if resume is None else f"{run_id}-restart{resume.restarts + 1}"
        mcap = open_log(self.config, self.log_dir, name,
                        {"port": self.config.robot.port, **resume_metadata(resume)})
        try:
            self.daemon = build_daemon(self.config, self._transport_factory(), log=mcap,
                                       run_id=run_id, notifier=self.notifier,
                                       checkpoint=store, resume=resume)
            self._run_task = asyncio.create_task(self.daemon.run(), name="btheta-run")
            self.last = await self._run_task
            log.info("run ended", run_id=run_id, reason=self.last.reason)
            if store is not None:
                store.end(checkpoint_status(self.last.reason, self.last.finished))
        except DaemonError as exc:
            log.error("run failed", run_id=run_id, error=str(exc))
            if self.start_now:
                raise
        finally:
            task, self._run_task = self._run_task, None
            if task is not None and not task.done():
                # We are being cancelled: the run must still stop the robot before the
                # log closes under it.
                task.cancel("service cancelled")
                await asyncio.gather(task, return_exceptions=True)
            self.daemon = None
            mcap.close()

    def _arm_watchdog(self) -> None:
        interval = watchdog_interval()
        if interval is None:
            return
        loop = asyncio.get_running_loop()

        def ping(*_: Any) -> None:
            # Liveness of the event loop itself: a blocked loop misses these and systemd
            # restarts us (the runner pings from the frame loop too).
            self.notifier.watchdog()
            self._watchdog = loop.call_at(loop.time() + interval / 2.0, ping)

        ping()
