"""Where a replay goes: an ``.rrd`` file (:func:`save_replay`, :func:`save_rrd`) or a spawned
rerun viewer (:func:`spawn_replay`, :func:`spawn`).

The logging itself is :class:`tactile_cli.views.replay.ReplayLog`; the layout is
:func:`tactile_cli.views.replay_layout.blueprint`, sent once the replay is logged (its
bounds are known then). :func:`save_replay` and :func:`spawn_replay` stream a recording
from its file (memory does not grow with its length); :func:`save_rrd` and :func:`spawn`
take a recording read whole.

An ``.rrd`` is written by this process, through :class:`tactile_cli.files.AtomicFile` (so
``path`` is either the whole file or as it was, and a full disk is this process's error,
naming the file): rerun's file sink writes into a pipe (a FIFO in a temporary folder) that a
thread of this process copies into the file as it comes; where there are no FIFOs the
stream goes to memory and is written at the end.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import socket
import sys
import tempfile
import threading
import uuid
from dataclasses import dataclass

import rerun as rr

from ..errors import ReplayError
from ..files import AtomicFile
from .replay import APPLICATION_ID, OfflineFit, log_recording, log_stream
from .replay_layout import blueprint

__all__ = ["OfflineFit", "ReplayError", "Replayed", "save_replay", "save_rrd", "spawn", "spawn_replay"]


def _stream() -> rr.RecordingStream:
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()), send_properties=False)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    return rec


class _Pump(threading.Thread):
    """Copies what rerun writes into a FIFO to an :class:`AtomicFile` as it comes; after a
    failed write (a full disk) it reads on (rerun's writer must not block) and keeps the error."""

    def __init__(self, fifo: str, out: AtomicFile):
        super().__init__(daemon=True, name="rrd-writer")
        self.fifo, self.out, self.error = fifo, out, None

    def run(self) -> None:
        try:
            with open(self.fifo, "rb", buffering=0) as f:
                while True:
                    data = f.read(1 << 20)
                    if not data:
                        return
                    if self.error is None:
                        try:
                            self.out.write(data)
                        except OSError as exc:
                            self.error = exc
        except OSError as exc:  # (the FIFO itself)
            self.error = self.error or exc


@contextlib.contextmanager
def _rrd_sink(out: AtomicFile):
    """A rerun stream whose .rrd bytes go into ``out`` (see the module docstring); the stream
    is flushed and closed at the end of the block, and any write error raised then."""
    rec = _stream()
    if not hasattr(os, "mkfifo"):  # (no FIFOs: to memory, written at the end)
        memory = rec.memory_recording()
        try:
            yield rec
            rec.flush()
            out.write(memory.drain_as_bytes())
        finally:
            rec.disconnect()
        return
    folder = tempfile.mkdtemp(prefix="tactile-rrd-")
    fifo = os.path.join(folder, "stream.rrd")
    pump = None
    try:
        os.mkfifo(fifo, 0o600)
        pump = _Pump(fifo, out)
        pump.start()  # (it opens the FIFO first: rerun's sink opens it for writing)
        rec.set_sinks(rr.FileSink(fifo))
        try:
            yield rec
            rec.flush()
        finally:
            rec.disconnect()  # rerun's writer closes the FIFO: the pump reads to its end
            pump.join()
        if pump.error is not None:
            raise pump.error
    finally:
        if pump is not None and pump.is_alive():  # the sink never opened the FIFO: release the pump
            with contextlib.suppress(OSError):
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
            pump.join(5)
        shutil.rmtree(folder, ignore_errors=True)


@dataclass(frozen=True)
class Replayed:
    """A replay written or shown: the ``.rrd`` (None for the viewer) and the recording's
    warnings (its assumptions first), known once it has been read to its end."""

    target: pathlib.Path | None
    warnings: tuple[str, ...]


def save_replay(recording_path, path, selection=None, fit: OfflineFit | None = None, force: bool = False,
                inputs=()) -> Replayed:
    """Stream the recording at ``recording_path`` into a rerun ``.rrd`` file at ``path`` (with
    the default blueprint), reading it once: memory does not grow with its length. ``fit``:
    show an offline fit's circles (:class:`~tactile_cli.views.replay.OfflineFit`), computed
    on the way. ``selection``: what to read and how (:class:`~tactile_cli.recording.Selection`).
    Raises RecordingError for a recording that cannot be read (the file is then left as it was)."""
    from ..recording import open_recording

    with open_recording(recording_path, selection, topics={"steps", "truth"}) as stream:
        with AtomicFile(path, force=force, inputs=(stream.path, *inputs)) as out:
            with _rrd_sink(out) as rec:
                rec.send_recording_name(stream.path.stem)
                log = log_stream(rec, stream, fit)
                rec.send_blueprint(blueprint(log), make_active=True)
        return Replayed(out.target, (*stream.info.assumptions, *stream.warnings))


def save_rrd(recording, path, fit_result=None, force: bool = False, inputs=(), calibration=None) -> pathlib.Path:
    """Write ``recording`` (read whole) as a rerun ``.rrd`` file (with the default blueprint);
    no viewer. ``path`` is either the whole file or as it was. Returns ``path``."""
    with AtomicFile(path, force=force, inputs=(recording.path, *inputs)) as out:
        with _rrd_sink(out) as rec:
            rec.send_recording_name(recording.path.stem)
            log = log_recording(rec, recording, fit_result, calibration)
            rec.send_blueprint(blueprint(log), make_active=True)
    return out.target


#: the viewer's port (rerun's default) and the address it listens on: this machine only
VIEWER_PORT = 9876
VIEWER_BIND = "127.0.0.1"
#: how long to wait for the viewer to take the data before giving up, s
FLUSH_TIMEOUT_S = 30.0
DISPLAY_TIMEOUT_S = 1.0


def has_display() -> bool:
    """Whether a display is configured (Linux: $DISPLAY or $WAYLAND_DISPLAY)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _answers(family, address) -> bool:
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.settimeout(DISPLAY_TIMEOUT_S)
        try:
            s.connect(address)
            return True
        except OSError:
            return False


def _x_server_answers(display: str) -> bool:
    """Whether the X server of ``display`` (``[host]:n[.screen]``) accepts a connection."""
    host, _, rest = display.rpartition(":")
    number = rest.split(".")[0]
    if not number.isdigit():
        return False
    if host in ("", "unix") or host.startswith("/"):
        path = host if host.startswith("/") else f"/tmp/.X11-unix/X{number}"
        return _answers(socket.AF_UNIX, path) or _answers(socket.AF_UNIX, "\0" + path)  # file or abstract socket
    return _answers(socket.AF_INET, (host, 6000 + int(number)))


def display_problem() -> str | None:
    """Why no window can open here (None when a display answers)."""
    if not sys.platform.startswith("linux"):
        return None
    wayland, display = os.environ.get("WAYLAND_DISPLAY"), os.environ.get("DISPLAY")
    if not (wayland or display):
        return "no display ($DISPLAY / $WAYLAND_DISPLAY unset) for the viewer"
    if wayland:
        path = wayland if os.path.isabs(wayland) else os.path.join(os.environ.get("XDG_RUNTIME_DIR", "/nonexistent"),
                                                                   wayland)
        if _answers(socket.AF_UNIX, path):
            return None
    if display and _x_server_answers(display):
        return None
    which = f"$DISPLAY={display}" if display else f"$WAYLAND_DISPLAY={wayland}"
    return f"the display {which} does not answer (no X or Wayland server there)"


def viewer_executable() -> str | None:
    """The ``rerun`` viewer beside this Python (the installed rerun-sdk's), else on PATH."""
    for name in ("rerun", "rerun.exe"):
        beside = pathlib.Path(sys.executable).with_name(name)
        if beside.is_file():
            return str(beside)
    return shutil.which("rerun")


def launch_viewer(port: int = VIEWER_PORT) -> None:
    """Start the rerun viewer listening on 127.0.0.1 only (rerun's own spawn listens on all
    interfaces); returns when it accepts connections, or raises."""
    import rerun_bindings  # rerun-sdk's native module: its spawn takes extra arguments

    rerun_bindings.spawn(port=port, memory_limit="75%", server_memory_limit="1GiB", hide_welcome_screen=False,
                         detach_process=True, executable_name="rerun", executable_path=viewer_executable(),
                         extra_args=["--bind", VIEWER_BIND], extra_env=[("RERUN_APP_ONLY", "true")])


def _viewer() -> rr.RecordingStream:
    """A stream connected to a freshly started viewer (see :func:`spawn`)."""
    problem = display_problem()
    if problem is not None:
        raise ReplayError(problem, field="save_path")
    rec = _stream()
    try:
        launch_viewer(VIEWER_PORT)
        rec.connect_grpc(f"rerun+http://{VIEWER_BIND}:{VIEWER_PORT}/proxy")
    except Exception as exc:  # the viewer binary is missing or cannot start
        why = " ".join(str(exc).split()).split(". ")[0][:120] or type(exc).__name__
        raise ReplayError(f"no display or viewer: the rerun viewer did not start ({why})", field="save_path") from None
    return rec


def _hand_over(rec: rr.RecordingStream, log) -> None:
    rec.send_blueprint(blueprint(log), make_active=True)
    try:
        rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
    except Exception as exc:
        why = " ".join(str(exc).split())[:120] or type(exc).__name__
        raise ReplayError(f"the rerun viewer stopped taking data ({why})", field="save_path") from None


def spawn(recording, fit_result=None, calibration=None) -> None:
    """Spawn the rerun viewer and stream a recording read whole to it (it goes on after we exit)."""
    rec = _viewer()
    rec.send_recording_name(recording.path.stem)
    _hand_over(rec, log_recording(rec, recording, fit_result, calibration))


def spawn_replay(recording_path, selection=None, fit: OfflineFit | None = None) -> Replayed:
    """Spawn the rerun viewer and stream the recording at ``recording_path`` to it from its
    file (memory does not grow with its length); the viewer goes on after we exit."""
    from ..recording import open_recording

    with open_recording(recording_path, selection, topics={"steps", "truth"}) as stream:
        rec = _viewer()
        rec.send_recording_name(stream.path.stem)
        _hand_over(rec, log_stream(rec, stream, fit))
        return Replayed(None, (*stream.info.assumptions, *stream.warnings))
