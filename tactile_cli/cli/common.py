"""What the commands share: the one error mapping (an option's key -> its flag), the
progress line, signals, output checks and stdout.

Light on purpose (click and the library's errors only; the rest when a command runs): the
command group is built from it without loading numpy, the simulator or the viewers.

Units at this boundary are the paper's (mm, degrees, N); the conversion to SI is in the
:class:`~tactile_cli.specs.ParamSpec` tables. Exit status: 0 success, 1 bad data, 2 usage
error (the table of :mod:`tactile_cli.errors`), 128 + n for a signal n (130 Ctrl-C, 143
SIGTERM, 129 SIGHUP).
"""

from __future__ import annotations

import contextlib
import errno
import functools
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import click

from ..errors import ObjectFileError, OutputError, ReplayError, SelectionError, TactileError, exit_status


class DataError(click.ClickException):
    """Bad data (exit status 1): one line."""

    exit_code = 1


class UsageFailure(click.ClickException):
    """A usage error (exit status 2): one line, no usage text."""

    exit_code = 2


# --- an option's key and its flag: the one mapping ---------------------------------------
def key_flag(key: str) -> str:
    """The flag an option key gives: ``force_n`` -> ``--force-n``."""
    return "--" + key.replace("_", "-")


def option_flag(field: str | None, ctx: click.Context | None = None) -> str | None:
    """The flag of the current command's option for the key ``field`` (the option of that
    name, or of a list of them: ``object`` -> ``--objects``), None when it has none."""
    ctx = ctx or click.get_current_context(silent=True)
    if ctx is None or not field:
        return None
    options = {p.name: p for p in ctx.command.params if isinstance(p, click.Option)}
    param = options.get(field) or options.get(f"{field}s")
    if param is None:
        return None
    return next((o for o in param.opts if o.startswith("--")), param.opts[0])


def flag_of(field: str, ctx: click.Context | None = None) -> str:
    """How the command line names the option ``field``: its flag (``force_n`` -> ``--force-n``);
    a table's key as a config file writes it (``plant.dt_ms`` -> ``[plant] dt_ms``); outside
    a command, the flag a key gives (``--key-with-dashes``); else the key itself."""
    from ..options.core import written

    flag = option_flag(field, ctx)
    if flag is not None:
        return flag
    if "." in field:
        return written(field)
    if (ctx or click.get_current_context(silent=True)) is None:
        return key_flag(field)
    return field


def given(field: str, ctx: click.Context | None = None) -> bool:
    """Whether the current command was given the option ``field`` on its command line."""
    ctx = ctx or click.get_current_context(silent=True)
    return ctx is not None and ctx.params.get(field) is not None


def describe(exc: TactileError) -> str:
    """The line of a library error on the command line: its ``field`` as the flag.

    An error about an option's value starts with the option (``--force-n: ...``); an
    ambiguous selection ends with the option that resolves it (``... with --joint-topic
    /x``); an output that exists, with the option that allows replacing it; an object file
    with bad data names its file already.
    """
    text = str(exc)
    if isinstance(exc, SelectionError):
        flag = option_flag(exc.field)
        if flag is not None and not given(exc.field):
            text += f" with {flag}" + (f" {exc.value}" if exc.value is not None else "")
        return text
    if isinstance(exc, ReplayError) and exc.field:  # no viewer: the file instead
        return f"{text}: use {flag_of(exc.field)} OUT.rrd and open it where there is a display (rerun OUT.rrd)"
    if isinstance(exc, OutputError):
        flag = option_flag("force")
        return f"{text} (use {flag} to overwrite)" if exc.exists and flag else text
    if exc.field and not isinstance(exc, ObjectFileError):
        return f"{flag_of(exc.field)}: {text}"
    return text


def to_click(exc: BaseException) -> click.ClickException:
    """The one mapping of library errors to what the command line prints and exits with
    (the exit status: :data:`tactile_cli.errors.EXIT_STATUS`)."""
    if isinstance(exc, TactileError):
        return (UsageFailure if exit_status(exc) == 2 else DataError)(describe(exc))
    notes = "".join(f"; {note}" for note in getattr(exc, "__notes__", ()))  # e.g. where the run so far is
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if exc.filename else ""
        limit = " (the file size limit of this shell, ulimit -f)" if exc.errno == errno.EFBIG else ""
        return DataError(f"{where}{exc.strerror or exc}{limit}{notes}")
    if isinstance(exc, MemoryError):
        return DataError(f"out of memory{notes}")
    raise TypeError(f"not a user-facing error: {exc!r}")


def handle_errors(func):
    """Run a command; library errors and OS errors become one line and an exit status, and
    SIGINT, SIGTERM and SIGHUP stop it where it is (a file being written is removed: they
    arrive as KeyboardInterrupt) with one line and 128 + the signal (commands that stop
    between steps, like ``simulate``, handle the signals themselves first)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with StopSignals(raise_interrupt=True) as signals:
            try:
                return func(*args, **kwargs)
            except (TactileError, OSError, MemoryError) as exc:
                raise to_click(exc) from None
            except KeyboardInterrupt:
                exit_interrupted(signals.exit_code, f"interrupted ({signals.name})")

    return wrapper


def render(warning) -> str:
    """A library warning with the option it advises, if the command has it
    (:class:`~tactile_cli.recording.samples.Advice`: ``setting`` and ``value``)."""
    flag = option_flag(getattr(warning, "setting", None))
    if flag is not None:
        others = [(option_flag(setting), value) for setting, value in getattr(warning, "also", ())]
        more = "".join(f" or {f} {v}" for f, v in others if f is not None)
        return f"{warning} (use {flag} {warning.value}{more})"
    return str(warning)


# --- options that exclude each other, outputs --------------------------------------------
def one_executor(workers, scheduler) -> None:
    """Local workers or a cluster's scheduler, not both."""
    if workers is not None and scheduler is not None:
        raise UsageFailure(f"{flag_of('workers')} and {flag_of('scheduler')} exclude each other (the cluster has "
                           "its own workers)")


def checked_outputs(outputs: dict, force: bool, inputs=()) -> dict:
    """Every output file of a command checked up front, at once (exit 2 naming its option):
    ``{"--output": path or None, "--rerun": ...}`` -> the same keys, checked paths (None where
    not given); no two may name one file (:func:`tactile_cli.files.check_outputs`)."""
    from ..files import check_outputs

    try:
        return check_outputs(list(outputs.items()), force, inputs)
    except OutputError as exc:
        option, exc.field = exc.field, None
        raise UsageFailure(f"{option}: {describe(exc)}") from None


def checked_output(path: str | None, force: bool, option: str, inputs=()) -> Path | None:
    """One output file checked up front (:func:`checked_outputs`)."""
    return checked_outputs({option: path}, force, inputs)[option]


def checked_folder(path: str | None, option: str, create: bool = True) -> Path | None:
    """An output folder checked (and created) up front (exit 2 naming ``option``)."""
    from ..files import check_folder

    if path is None:
        return None
    try:
        return check_folder(path, create)
    except OutputError as exc:
        raise UsageFailure(f"{option}: {describe(exc)}") from None


@contextlib.contextmanager
def output(path, force: bool, inputs=()):
    """``write(text)`` into ``path`` (written atomically, kept only when the block succeeds) or,
    with ``path`` None, onto stdout as it comes."""
    from ..files import AtomicFile

    if path is None:
        yield functools.partial(stdout_write, newline=False)
        return
    with AtomicFile(path, force=force, inputs=inputs, text=True) as f:
        yield f.write
    click.echo(f"wrote {f.target}", err=True)


def warn(text: str) -> None:
    click.echo(f"warning: {text}", err=True)


class Progress:
    """One status line on stderr: rewritten in place on a terminal, sparse lines otherwise."""

    def __init__(self, every_s: float = 30.0):
        self.tty = sys.stderr.isatty()
        self.every_s = every_s
        self.last_t = -math.inf
        self.shown = False

    def show(self, text: str, force: bool = False) -> None:
        now = time.monotonic()
        if self.tty:
            click.echo(f"\r{text}\x1b[K", err=True, nl=False)
            self.shown = True
        elif force or now - self.last_t >= self.every_s:
            click.echo(text, err=True)
        self.last_t = now

    def note(self, text: str) -> None:
        """A line of its own (e.g. a failure), above the status line."""
        click.echo(f"\r{text}\x1b[K" if self.tty else text, err=True)

    def close(self) -> None:
        if self.tty and self.shown:
            click.echo("", err=True)
            self.shown = False


#: the signals that ask a long command to stop cleanly, and their exit status
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


class StopSignals:
    """A context in which SIGINT, SIGTERM and SIGHUP ask the work to stop between two steps.

    The first one sets :meth:`is_set` (and, with ``raise_interrupt``, raises
    KeyboardInterrupt where the main thread is) and restores the previous handlers (a
    second one acts at once: inside a command, whose :func:`handle_errors` holds a context
    with ``raise_interrupt``, as a KeyboardInterrupt where it lands); :attr:`signum` is the
    signal received, :attr:`exit_code` 128 + it. Outside the main thread it does nothing
    (the default handlers stay).
    """

    def __init__(self, raise_interrupt: bool = False):
        self._event = threading.Event()
        self.signum: int | None = None
        self._previous: dict[int, object] = {}
        self._raise = raise_interrupt

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is not threading.main_thread():
            return self

        def handler(signum, frame):
            self.signum = signum
            self._event.set()
            self._restore()
            if self._raise:
                raise KeyboardInterrupt

        for sig in STOP_SIGNALS:
            try:
                self._previous[sig] = signal.signal(sig, handler)
            except (ValueError, OSError):
                pass
        return self

    def _restore(self) -> None:
        for sig, previous in self._previous.items():
            try:
                signal.signal(sig, previous)
            except (ValueError, OSError, TypeError):
                pass
        self._previous = {}

    def is_set(self) -> bool:
        return self._event.is_set()

    @property
    def exit_code(self) -> int:
        return 128 + (self.signum or signal.SIGINT)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum or signal.SIGINT).name

    def __exit__(self, *exc) -> bool:
        self._restore()
        return False


def exit_interrupted(code: int, text: str) -> None:
    try:
        click.echo(text, err=True)
    except OSError:  # no terminal left to say it on (SIGHUP)
        pass
    sys.exit(code)


def silence_stdout() -> None:
    """Point stdout at /dev/null (what is still buffered for a full or closed stdout is
    dropped there instead of failing again at exit)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, sys.stdout.fileno())
        finally:
            os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no file descriptor (a test's captured stdout)
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass


def stdout_write(text: str, newline: bool = True, what: str = "the result") -> None:
    """Print ``what`` (a result, the help, the version) on stdout; a closed stdout is exit 1,
    a full one one line on stderr and exit 1."""
    try:
        sys.stdout.write(text + "\n" if newline else text)
        sys.stdout.flush()
    except BrokenPipeError:
        silence_stdout()
        sys.exit(1)
    except OSError as exc:
        silence_stdout()
        raise DataError(f"cannot write {what} to stdout: {exc.strerror or exc}") from None
