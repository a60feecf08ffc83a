"""Typed errors of the library: every error class of the package, and its exit status.

Every error is one line of text plus what it is about, given by keyword, in one order for
all classes::

    SomeError(message, *, field=None, path=None, key=None)

* ``field``: the option whose value is at fault, by its key in the option system
  (:mod:`tactile_cli.options`: ``"force_n"``, ``"window"``, ``"plant.dt_ms"``,
  ``"scheduler"``, ``"joint_topic"``), or the SI field of a dataclass when no key exists;
* ``path``: the file or folder it is about;
* ``key``: the key inside a file (a config or grid file's key, a metadata key).

``ReplayError`` is also importable from :mod:`tactile_cli.views.replay_viewer`,
``SelectionError`` and ``MissingTopicError`` from :mod:`tactile_cli.recording.reader`.

A few classes carry more, also by keyword: :class:`SelectionError` ``value`` (the value of
``field`` that would resolve it), :class:`MissingTopicError` ``msgtype``,
:class:`OutputError` ``exists`` (the output is there and was not to be replaced).

Library messages describe the problem in the library's own terms (an option's key in the
paper's units, a file, a metadata key); they never name a command-line flag. The command
line turns ``field`` into its flag in one place (:func:`tactile_cli.cli.common.to_click`)
and never parses a message.

The exit status of each class is :data:`EXIT_STATUS`, the one table the command line maps
errors with (a subclass not listed takes its nearest listed base's):

=========================  ==================================================================  ====
error                      raised for                                                          exit
=========================  ==================================================================  ====
:class:`TactileError`      the base of all (any other library error)                           1
:class:`ParameterError`    a run, controller, plant or reading option out of range (``field``)  2
:class:`ObjectError`       an object specification: name, size, mass ... (``field``)            2
:class:`ObjectFileError`   an object file that exists but holds no usable outline (``path``)   1
:class:`ConfigError`       a TOML file: syntax, unknown key, wrong type (``path``, ``key``)     2
:class:`GridError`         a sweep grid: a bad key, cell or value (``key`` or ``field``)       2
:class:`SweepError`        a sweep that cannot run: no cluster, its folder in use               1
:class:`RecordingError`    a recording missing, unreadable or with bad data (``path``)         1
:class:`SelectionError`    topics or pads to read that are ambiguous or absent (``field``)      2
:class:`MissingTopicError` a recording without a topic of a type the reading needs              1
:class:`OutputError`       an output that cannot or must not be written (``path``)             1
:class:`ReplayError`       the rerun viewer cannot be shown (no display, it failed to start)   1
=========================  ==================================================================  ====

An :class:`OutputError` found while the command line checks its outputs up front, before
any work (``--output``, ``--save``, ``--plots``), is a usage error there (exit 2); one
found later (the target appeared meanwhile, the disk filled up) is bad data (exit 1).
"""

from __future__ import annotations


class TactileError(Exception):
    """Base of the library's errors: one line of text, plus what it is about.

    ``TactileError(message, *, field=None, path=None, key=None)``. Errors pickle (a sweep
    carries them between processes) with all their attributes.
    """

    def __init__(self, message, *, field: str | None = None, path=None, key: str | None = None, **extra):
        self.message = str(message)
        self.field, self.path, self.key = field, path, key
        for name, value in extra.items():
            if name not in self._EXTRA:
                raise TypeError(f"{type(self).__name__} got an unexpected keyword argument {name!r}")
            setattr(self, name, value)
        for name in self._EXTRA:
            if not hasattr(self, name):
                setattr(self, name, self._EXTRA[name])
        super().__init__(self._text())

    #: keywords of the class beyond field, path and key, and their defaults
    _EXTRA: dict = {}

    def _text(self) -> str:
        return self.message

    def __reduce__(self):
        return _rebuild, (type(self), self.args[0], dict(self.__dict__))


def _rebuild(cls, text, state):
    exc = cls.__new__(cls)
    Exception.__init__(exc, text)
    exc.__dict__.update(state)
    return exc


class ParameterError(TactileError, ValueError):
    """A parameter value is invalid.

    ``field`` is the parameter's key as users give it (a key of
    :data:`tactile_cli.run.options.SPECS`, e.g. ``"force_n"``, ``"window"``,
    ``"plant.dt_ms"``), or the SI field name of a dataclass when no key exists.
    """



class ObjectError(ParameterError):
    """An object specification is invalid (``field``: ``object``, ``size``, ``mass_g``, ...)."""



class ObjectFileError(ObjectError):
    """An object file exists but its content is not a usable outline (bad data, exit 1)."""


class ConfigError(TactileError, ValueError):
    """A configuration or grid file is invalid: syntax, an unknown key, a wrong type.

    The text names the file and the key (``path: key: message``; ``key`` None for a
    syntax error or a missing file).
    """

    def _text(self) -> str:
        where = [p for p in (self.path, self.key) if p]
        return ": ".join([*where, self.message])


class GridError(TactileError, ValueError):
    """A sweep grid is invalid (a usage error): one line naming the key, cell or file."""



class SweepError(TactileError):
    """A sweep cannot run (no cluster, the folder is in use, no readable result): one line."""


class RecordingError(TactileError):
    """A recording is missing, unreadable or holds bad data (one line naming the file)."""



class SelectionError(RecordingError):
    """The topics or pads to read are ambiguous or absent; ``field`` is the setting to give
    (``value``: the value that would do, when the reader knows it)."""

    _EXTRA = {"value": None}


class MissingTopicError(RecordingError):
    """The recording has no topic of a type the reading needs (``msgtype``)."""

    _EXTRA = {"msgtype": None}


class OutputError(TactileError):
    """An output file or folder cannot or must not be written (``path``); ``exists``: it
    is there and the writer was not allowed to replace it."""

    _EXTRA = {"exists": False}


class ReplayError(TactileError):
    """The viewer cannot be shown (no display, viewer failed to start); one line. ``field``:
    the option that writes the replay to a file instead."""


#: the exit status of each error class (the module docstring's table; a test checks both)
EXIT_STATUS: dict[type, int] = {
    TactileError: 1,
    ParameterError: 2,
    ObjectError: 2,
    ObjectFileError: 1,
    ConfigError: 2,
    GridError: 2,
    SweepError: 1,
    RecordingError: 1,
    SelectionError: 2,
    MissingTopicError: 1,
    OutputError: 1,
    ReplayError: 1,
}


def exit_status(exc: TactileError) -> int:
    """The exit status of a library error: its class's in :data:`EXIT_STATUS`, else its
    nearest listed base's."""
    for cls in type(exc).__mro__:
        if cls in EXIT_STATUS:
            return EXIT_STATUS[cls]
    raise TypeError(f"not a library error: {exc!r}")


__all__ = ["ConfigError", "EXIT_STATUS", "GridError", "MissingTopicError", "ObjectError", "ObjectFileError",
           "OutputError", "ParameterError", "RecordingError", "ReplayError", "SelectionError", "SweepError",
           "TactileError", "exit_status"]
