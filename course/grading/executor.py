"""The sandboxed side of the grader: run a submission's cells, answer calls, over two pipes.

``python -m course.grading.executor READ_FD WRITE_FD LOG [MAX_LOG]`` is started by :mod:`course.grading.remote` inside
the sandbox (:mod:`course.grading.sandbox`). It runs the cells it is sent in an IPython
``InteractiveShell`` (so magics work; ``%matplotlib ...`` is made harmless, history is off)
and answers the trusted grader's requests. Everything here is untrusted: the student's code
runs in this process and may change anything in it, so the grader treats every reply as
data to validate (:mod:`course.grading.wire`), never as a verdict.

The protocol is framed JSON: a 4-byte big-endian length, then the message. Each request
carries an ``id`` that its reply repeats. Requests (``op``):

- ``run`` ``{source}``: run a cell -> ``{status: "ok" | "error", error}``;
- ``lookup`` ``{name}``: -> ``{state: "missing" | "function" | "value" | "unreadable", type, value}``;
- ``call`` ``{name, args, kwargs}``: call the student's function with decoded data (a
  function of the check's crosses as a stub whose calls send ``{callback, args, kwargs}`` back and
  wait for ``{result}`` or ``{error}``) ->
  ``{outcome: "return", value, mutated}`` (``mutated``: the names of the arguments it changed in
  place), ``"not implemented"`` (``where``), ``"raised"`` (``error``) or ``"unsendable"``
  (``error``); every reply to a call carries ``reached``, the package's, numpy's and scipy's
  functions the call ran (:mod:`course.exercises.callwatch`). The executor is never told which of them are
  forbidden: the grader judges that.

The student's stdout and stderr go to a bounded log file inside the sandbox; the protocol
uses its own file descriptors, which child processes do not inherit.
"""

from __future__ import annotations

import os
import signal
import struct
import sys

MAX_LOG = 1_000_000  # characters of the student's output kept in the log
MAX_REQUEST = 256 * 2**20
_HEADER = struct.Struct(">I")


class BoundedLog:
    """A text stream that keeps the first ``limit`` characters written to it and drops the rest."""

    def __init__(self, fh, limit: int = MAX_LOG):
        self._fh, self._left = fh, limit
        self.encoding, self.errors = "utf-8", "replace"

    def write(self, text) -> int:
        text = str(text)
        if self._left > 0:
            piece = text[: self._left]
            self._left -= len(piece)
            try:
                self._fh.write(piece)
            except (OSError, ValueError):
                self._left = 0
        return len(text)

    def flush(self) -> None:
        try:
            self._fh.flush()
        except (OSError, ValueError):
            pass

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        return self._fh.fileno()

    def writable(self) -> bool:
        return True


def read_frame(fd: int) -> bytes | None:
    """One framed message from ``fd`` (blocking), or ``None`` at end of file."""
    head = _read_exactly(fd, _HEADER.size)
    if head is None:
        return None
    (size,) = _HEADER.unpack(head)
    if size > MAX_REQUEST:
        raise ValueError(f"request of {size} bytes")
    return _read_exactly(fd, size)


def _read_exactly(fd: int, n: int) -> bytes | None:
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def write_frame(fd: int, payload: bytes) -> None:
    """Write one framed message to ``fd``."""
    data = _HEADER.pack(len(payload)) + payload
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _text(exc: BaseException, limit: int = 500) -> str:
    try:
        message = str(exc)
    except Exception:  # noqa: BLE001 - an exception whose __str__ fails
        message = "<unprintable>"
    text = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Executor:
    """The student's namespace in an IPython shell, and the handlers of the requests."""

    def __init__(self, rfd: int, wfd: int):
        from IPython.core.interactiveshell import InteractiveShell

        self.rfd, self.wfd = rfd, wfd
        from traitlets.config import Config

        config = Config()
        config.HistoryManager.enabled = False
        config.InteractiveShell.colors = "NoColor"
        config.InteractiveShell.xmode = "Plain"
        self.shell = InteractiveShell.instance(config=config)
        self.shell.register_magic_function(lambda line="", cell=None: None, "line_cell", "matplotlib")
        from course.exercises.callwatch import graded_call, reached

        self._graded_call, self._reached = graded_call, reached  # bound before any student code runs

    def run(self, msg: dict) -> dict:
        result = self.shell.run_cell(str(msg["source"]), store_history=False)
        error = result.error_before_exec or result.error_in_exec
        return {"status": "error", "error": _text(error)} if error is not None else {"status": "ok", "error": ""}

    def lookup(self, msg: dict) -> dict:
        from course.grading.wire import WireError, encode

        name = str(msg["name"])
        ns = self.shell.user_ns
        if name not in ns:
            return {"state": "missing"}
        obj = ns[name]
        kind = type(obj).__name__
        if callable(obj):
            return {"state": "function", "type": kind}
        try:
            return {"state": "value", "type": kind, "value": encode(obj)}
        except (WireError, RecursionError) as exc:
            return {"state": "unreadable", "type": kind, "error": str(exc)}

    def call(self, msg: dict) -> dict:
        from course.exercises.assertions import exception_names
        from course.exercises.checks import _innermost_function, argument_copies, changed_arguments
        from course.grading.wire import WireError, decode, encode

        func = self.shell.user_ns.get(str(msg["name"]))
        if not callable(func):
            return {"outcome": "raised", "error": f"TypeError: {msg['name']} is not a function"}
        args, kwargs = decode(msg["args"], callback=self._callback(msg["id"])), decode(msg["kwargs"])
        before = argument_copies(args, kwargs)
        try:
            out = self._graded_call(func, args, kwargs)
        except NotImplementedError as exc:
            return {"outcome": "not implemented", "where": _innermost_function(exc), "reached": self._reached()}
        except BaseException as exc:  # noqa: BLE001 - SystemExit and KeyboardInterrupt are the student's too
            return {"outcome": "raised", "error": _text(exc), "types": list(exception_names(exc))[:20],
                    "reached": self._reached()}
        reached = self._reached()
        try:
            mutated = changed_arguments(func, before, (args, kwargs))
        except Exception:  # noqa: BLE001 - an argument the student's code broke
            mutated = ["an argument"]
        try:
            return {"outcome": "return", "value": encode(out), "mutated": mutated, "reached": reached}
        except (WireError, RecursionError) as exc:
            return {"outcome": "unsendable", "error": f"a value the grader cannot read ({exc})", "reached": reached}


    def _callback(self, token: str):
        """Functions standing for the check's own: each call goes back to the grader, as data."""
        import json

        from course.grading.wire import decode, encode

        def make(index: int):
            def grader_function(*args, **kwargs):
                request = {"id": token, "callback": index, "args": encode(list(args)), "kwargs": encode(dict(kwargs))}
                write_frame(self.wfd, json.dumps(request, allow_nan=False).encode())
                raw = read_frame(self.rfd)
                if raw is None:
                    raise SystemExit(0)  # the grader has gone
                reply = json.loads(raw)
                if "error" in reply:
                    raise GraderFunctionError(str(reply["error"]))
                return decode(reply.get("result"))

            return grader_function

        return make


class GraderFunctionError(Exception):
    """A function the check gave to the student's code raised (in the grader) when called with these values."""


def _prepare_matplotlib() -> None:
    """Copy the prebuilt font cache (bound read-only) so matplotlib does not rebuild it (seconds)."""
    from course.grading.sandbox import MPL_CACHE

    target = os.environ.get("MPLCONFIGDIR")
    if not target or not os.path.isdir(MPL_CACHE):
        return
    os.makedirs(target, exist_ok=True)
    for name in os.listdir(MPL_CACHE):
        if name.endswith(".json"):
            with open(os.path.join(MPL_CACHE, name), "rb") as src, open(os.path.join(target, name), "wb") as dst:
                dst.write(src.read())


def main(argv: list[str]) -> int:
    """Serve requests on the two descriptors until the grader closes its end."""
    import json

    rfd, wfd, log_path = int(argv[0]), int(argv[1]), argv[2]
    max_log = int(argv[3]) if len(argv) > 3 else MAX_LOG
    os.set_inheritable(rfd, False)
    os.set_inheritable(wfd, False)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a full file is an error for the writer, not a kill
    log = open(log_path, "a", encoding="utf-8", errors="replace")  # noqa: SIM115 - lives as long as the process
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(log.fileno(), 1)
    os.dup2(log.fileno(), 2)
    sys.stdout = sys.stderr = BoundedLog(log, max_log)
    sys.modules.setdefault("jedi", None)  # completion is not needed: IPython starts 0.3 s sooner
    from course.exercises.callwatch import install

    install()  # before any student code: the record of what a graded call reaches (course.exercises.callwatch)
    _prepare_matplotlib()
    executor = Executor(rfd, wfd)
    handlers = {"run": executor.run, "lookup": executor.lookup, "call": executor.call}
    write_frame(wfd, json.dumps({"id": "hello", "pid": os.getpid()}).encode())
    while True:
        raw = read_frame(rfd)
        if raw is None:
            return 0
        msg = json.loads(raw)
        try:
            reply = handlers[msg["op"]](msg)
        except Exception as exc:  # noqa: BLE001 - a malformed request, or the executor broken by student code
            reply = {"outcome": "raised", "status": "error", "state": "missing", "error": _text(exc)}
        reply["id"] = msg.get("id")
        try:
            payload = json.dumps(reply, allow_nan=False).encode()
        except (TypeError, ValueError) as exc:
            payload = json.dumps({"id": msg.get("id"), "outcome": "unsendable", "status": "error",
                                  "error": _text(exc)}).encode()
        write_frame(wfd, payload)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
