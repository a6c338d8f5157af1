"""The trusted side of the sandbox boundary: the executor's session and the grader's backend.

:class:`Session` runs a submission's cells, in order, in one executor process
(:mod:`course.grading.executor`, sandboxed by :mod:`course.grading.sandbox`), with a per-cell and a total time
limit. A cell that hangs or kills the executor is skipped: the executor is restarted and the
cells before it replayed. :class:`RemoteBackend` is what the check cells, run in the grader's
own process, see through :func:`course.exercises.checks.use_backend`: the answer is a proxy whose calls
cross the boundary as data (:mod:`course.grading.wire`), each within the question's time limit.

Every reply is untrusted: it must repeat the request's random id, fit a size limit and decode
as data; anything else means the student's code tampered with the channel, which flags the
question for the instructor. Nothing the executor says can do more than choose the values the
student's functions return.
"""

from __future__ import annotations

import json
import os
import secrets
import select
import signal
import sys
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from course.exercises.assertions import _call_text
from course.exercises.callwatch import forbidden_code
from course.exercises.checks import Points, QuestionResult, _judge_record, changed_message
from course.exercises.outcomes import (
    AnswerMissing,
    ForbiddenUse,
    NotImplementedByStudent,
    StudentCallFailed,
    StudentError,
)
from course.grading import wire
from course.grading.cgroups import Cgroup, CgroupError
from course.grading.executor import _HEADER, MAX_LOG
from course.grading.sandbox import Limits, launch

__all__ = ["Channel", "ChannelError", "Session", "RemoteBackend", "DEFAULT_MAX_REPLY"]

DEFAULT_MAX_REPLY = 16 * 2**20  # bytes of one reply
STARTUP_TIMEOUT = 60.0
MAX_RESTARTS = 5
KERNEL_DIED = "the kernel died while running this cell (os._exit, a crash, or memory exhausted)"


class ChannelError(Exception):
    """The executor did not answer properly: ``kind`` is "timeout", "dead", "tampered" or "too big"."""

    def __init__(self, kind: str, detail: str = ""):
        super().__init__(f"{kind}: {detail}" if detail else kind)
        self.kind = kind
        self.detail = detail


class Channel:
    """One executor process and the framed JSON protocol to it, with deadlines on every byte."""

    def __init__(self, *, sandboxed: bool, limits: Limits, uid: int | None, workdir: Path,
                 mpl_cache: Path | None = None, max_reply: int = DEFAULT_MAX_REPLY, max_log: int = MAX_LOG,
                 cgroup: bool = False):
        self.sandboxed, self.limits, self.uid, self.max_log = sandboxed, limits, uid, max_log
        self.workdir, self.mpl_cache, self.max_reply = Path(workdir), mpl_cache, max_reply
        self.want_cgroup = cgroup
        self.cgroup: Cgroup | None = None
        self.cgroup_problem = "" if cgroup else "not asked for"
        self.usage = {"cpu_seconds": 0.0, "memory_peak": 0, "oom_kills": 0}  # of the group, when it is removed
        self.proc = None
        self._r = self._w = None
        self._buffer = b""

    def start(self, timeout: float = STARTUP_TIMEOUT) -> None:
        """Start the executor and wait for its greeting."""
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        scratch = self.workdir / "scratch"
        scratch.mkdir(parents=True, exist_ok=True)
        log = "/tmp/executor.log" if self.sandboxed else str(self.workdir / "executor.log")
        argv = [os.path.realpath(sys.executable), "-s", "-m", "course.grading.executor", str(req_r), str(rep_w), log,
                str(self.max_log)]
        self._stderr = open(self.workdir / "executor.stderr", "wb")  # noqa: SIM115 - closed in close()
        if self.want_cgroup:
            try:
                self.cgroup = Cgroup.create(memory=self.limits.memory, processes=self.limits.processes,
                                            cpus=self.limits.cpus)
            except CgroupError as exc:
                self.cgroup_problem = str(exc)
        try:
            self.proc = launch(argv, sandboxed=self.sandboxed, limits=self.limits, uid=self.uid,
                               pass_fds=(req_r, rep_w), stderr=self._stderr, cwd=scratch, mpl_cache=self.mpl_cache,
                               cgroup=self.cgroup)
        finally:
            os.close(req_r)
            os.close(rep_w)
        self._r, self._w, self._buffer = rep_r, req_w, b""
        os.set_blocking(self._r, False)
        os.set_blocking(self._w, False)
        hello = self._receive(time.monotonic() + timeout)
        if hello.get("id") != "hello":
            raise ChannelError("tampered", "no greeting")

    def startup_error(self) -> str:
        """The last line the executor wrote before it redirected its output (why it failed to start)."""
        try:
            lines = (self.workdir / "executor.stderr").read_bytes()[-4000:].decode("utf-8", "replace").splitlines()
        except OSError:
            return ""
        return lines[-1].strip() if lines else ""

    def cpu_seconds(self) -> float | None:
        """CPU time the sandbox has used so far (every process in it), or ``None`` without a cgroup."""
        return self.cgroup.cpu_seconds() if self.cgroup is not None else None

    def request(self, op: str, timeout: float, *, on_callback=None, cpu_limit: float | None = None,
                **fields) -> dict:
        """Send a request and return its reply; :class:`ChannelError` when there is none in time.

        ``timeout`` is wall-clock seconds; ``cpu_limit``, where the sandbox has a cgroup, the CPU
        seconds the sandbox may spend on it (``ChannelError("timeout", "cpu")`` past them).
        While a call runs, the student's code may call a function of the check's: the
        executor then sends ``{callback, args, kwargs}``, which ``on_callback`` answers.
        """
        if self.proc is None:
            raise ChannelError("dead", "no executor")
        token = secrets.token_hex(16)
        payload = json.dumps({"op": op, "id": token, **fields}, allow_nan=False).encode()
        deadline = time.monotonic() + max(timeout, 0.05)
        budget = None
        if cpu_limit is not None and self.cgroup is not None:
            budget = self.cgroup.cpu_seconds() + cpu_limit
        self._send(_HEADER.pack(len(payload)) + payload, deadline)
        reply = self._receive(deadline, budget)
        while on_callback is not None and reply.get("id") == token and "callback" in reply:
            answer = json.dumps({"id": token, **on_callback(reply)}, allow_nan=False).encode()
            self._send(_HEADER.pack(len(answer)) + answer, deadline)
            reply = self._receive(deadline, budget)
        if reply.get("id") != token:
            raise ChannelError("tampered", "a reply that does not answer the request")
        return reply

    def _send(self, data: bytes, deadline: float) -> None:
        view = memoryview(data)
        while view:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ChannelError("timeout")
            _, ready, _ = select.select([], [self._w], [], left)
            if not ready:
                continue
            try:
                n = os.write(self._w, view)
            except BlockingIOError:
                continue
            except (BrokenPipeError, OSError) as exc:
                raise ChannelError("dead", str(exc)) from exc
            view = view[n:]

    def _receive(self, deadline: float, cpu_budget: float | None = None) -> dict:
        while True:
            if len(self._buffer) >= _HEADER.size:
                (size,) = _HEADER.unpack(self._buffer[: _HEADER.size])
                if size > self.max_reply:
                    raise ChannelError("too big", f"{size / 2**20:.1f} MB, over the limit of "
                                                  f"{self.max_reply / 2**20:g} MB")
                if len(self._buffer) >= _HEADER.size + size:
                    raw = self._buffer[_HEADER.size: _HEADER.size + size]
                    self._buffer = self._buffer[_HEADER.size + size:]
                    try:
                        msg = wire.parse(raw)
                    except wire.WireError as exc:
                        raise ChannelError("tampered", f"a reply that is not JSON ({exc})") from exc
                    if not isinstance(msg, dict):
                        raise ChannelError("tampered", "a reply that is not an object")
                    return msg
            left = deadline - time.monotonic()
            if left <= 0:
                raise ChannelError("timeout")
            if cpu_budget is not None and self.cgroup.cpu_seconds() > cpu_budget:
                raise ChannelError("timeout", "cpu")
            ready, _, _ = select.select([self._r], [], [], left if cpu_budget is None else min(left, 0.1))
            if not ready:
                continue
            try:
                chunk = os.read(self._r, 1 << 20)
            except BlockingIOError:
                continue
            except OSError as exc:
                raise ChannelError("dead", str(exc)) from exc
            if not chunk:
                raise ChannelError("dead")
            self._buffer += chunk

    def close(self) -> None:
        """Kill the executor and everything it started (the sandbox goes with it)."""
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            try:
                self.proc.kill()
            except OSError:
                pass
            self.proc.wait()
            self.proc = None
        if self.cgroup is not None:
            self.usage = {"cpu_seconds": self.cgroup.cpu_seconds(), "memory_peak": self.cgroup.memory_peak() or 0,
                          "oom_kills": self.cgroup.oom_kills()}
            self.cgroup.remove()
            self.cgroup = None
        for fd in (self._r, self._w):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._r = self._w = None
        if getattr(self, "_stderr", None) is not None:
            self._stderr.close()
            self._stderr = None


@dataclass
class Session:
    """A submission's cells in one executor, with restarts and replays; the channel for the checks.

    ``open_channel()`` returns a started :class:`Channel`. Cells run with :meth:`run_cell`;
    a cell that times out or kills the executor is skipped, and the executor is restarted
    with the cells run so far replayed, so it costs only what depends on it.
    """

    open_channel: object
    cell_timeout: float
    deadline: float
    max_restarts: int = MAX_RESTARTS
    history: list = field(default_factory=list)  # (index, source) of the cells the executor has run
    outcomes: dict = field(default_factory=dict)  # cell index -> {"status", "error"}
    tampered: str = ""  # what the student's code did to the channel, if anything
    starts: int = 0
    channel: Channel | None = None
    broken: str = ""  # why no executor can be had any more
    usage: dict = field(default_factory=lambda: {"cpu_seconds": 0.0, "memory_peak": 0, "oom_kills": 0})
    cgroup_problem: str = ""  # why the sandbox had no cgroup ("" when it had one)
    last_cpu: float | None = None

    def remaining(self) -> float:
        return self.deadline - time.monotonic()

    def _limit(self, limit: float) -> float:
        """``limit`` cut to the time left; :class:`ChannelError` ("timeout", "total") when none is."""
        left = self.remaining()
        if left <= 0.5:
            raise ChannelError("timeout", "total")
        return min(limit, left)

    def _ensure(self) -> None:
        """An executor with the history replayed, started afresh after a failure; raises ChannelError."""
        while self.channel is None:
            if self.broken:
                raise ChannelError("dead", self.broken)
            if self.starts > self.max_restarts:
                self.broken = "not run: too many timeouts or kernel deaths"
                raise ChannelError("dead", self.broken)
            self.starts += 1
            try:
                channel = self.open_channel()
            except (ChannelError, OSError) as exc:
                self.broken = f"the sandbox did not start ({exc})"
                raise ChannelError("dead", self.broken) from exc
            try:
                self._replay(channel)
            except BaseException:
                channel.close()
                raise

    def _replay(self, channel: Channel) -> None:
        for index, source in list(self.history):
            limit = self._limit(self.cell_timeout)
            try:
                channel.request("run", limit, source=source)
            except ChannelError as exc:  # the replay went another way: skip that cell too
                channel.close()
                self.history = [(i, s) for i, s in self.history if i != index]
                self.outcomes[index] = self._failure(exc, limit)
                return
        self.channel = channel

    def _drop(self) -> None:
        if self.channel is not None:
            self.channel.close()
            self._account(self.channel)
            self.channel = None

    def _account(self, channel: Channel) -> None:
        self.usage["cpu_seconds"] += channel.usage["cpu_seconds"]
        self.usage["memory_peak"] = max(self.usage["memory_peak"], channel.usage["memory_peak"])
        self.usage["oom_kills"] += channel.usage["oom_kills"]
        if channel.cgroup_problem:
            self.cgroup_problem = channel.cgroup_problem

    @property
    def cpu_accounted(self) -> bool:
        """Whether the executor runs in a cgroup, so that its CPU time can be measured."""
        return self.channel is not None and self.channel.cgroup is not None

    def _failure(self, exc: ChannelError, limit: float) -> dict:
        if exc.kind == "timeout" and exc.detail == "total":
            return {"status": "not run", "error": "total time limit reached"}
        if exc.kind == "timeout":
            return {"status": "timeout", "error": f"timed out after {limit:g} s (an infinite loop?)"}
        if exc.kind == "tampered":
            self.tampered = self.tampered or exc.detail
            return {"status": "tampered", "error": "the cell tampered with the grader's channel"}
        if exc.kind == "too big":
            return {"status": "dead", "error": f"the cell sent too much data ({exc.detail})"}
        if exc.detail.startswith("not run") or exc.detail.startswith("the sandbox did not start"):
            return {"status": "not run", "error": exc.detail}
        return {"status": "dead", "error": KERNEL_DIED}

    def run_cell(self, index: int, source: str) -> dict:
        """Run one cell; its outcome ``{"status": "ok" | "error" | "timeout" | "dead" | "not run", "error"}``."""
        limit = self.cell_timeout
        try:
            self._ensure()
            limit = self._limit(self.cell_timeout)
            reply = self.channel.request("run", limit, source=source)
        except ChannelError as exc:
            outcome = self._failure(exc, limit)
            if outcome["status"] not in ("not run",):
                self._drop()
        else:
            self.history.append((index, source))
            status = reply.get("status")
            outcome = {"status": status if status in ("ok", "error") else "error",
                       "error": str(reply.get("error", ""))[:500]}
        self.outcomes[index] = outcome
        return outcome

    def request(self, op: str, limit: float, *, on_callback=None, cpu_limit: float | None = None,
                **fields) -> dict:
        """A lookup or a call; on a failure the executor is dropped (the next use restarts it) and the error raised.

        ``last_cpu`` is then the CPU time the sandbox spent on it (``None`` without a cgroup).
        """
        self._ensure()
        self.last_cpu = None
        channel = self.channel
        before = channel.cpu_seconds()
        try:
            reply = channel.request(op, self._limit(limit), on_callback=on_callback, cpu_limit=cpu_limit, **fields)
            after = channel.cpu_seconds()
            if before is not None and after is not None:
                self.last_cpu = max(0.0, after - before)
            return reply
        except ChannelError as exc:
            if exc.kind == "tampered":
                self.tampered = self.tampered or exc.detail
            if not (exc.kind == "timeout" and exc.detail == "total"):
                self._drop()
            raise

    def close(self) -> None:
        """Stop the executor (and its sandbox)."""
        self._drop()


TAMPERED = "tampering with the grader's channel to the sandbox"


class RemoteBackend:
    """The official grader's backend: answers from the sandbox, judgement and randomness from here.

    ``judge(question) -> ForbiddenUse | None`` is the static judgement of the answer's source
    (:mod:`course.grading.provenance`); ``seed`` is this grading run's secret, which the sandbox never
    sees; ``accepted`` holds the grade ids whose flag the instructor reviewed and accepted.
    """

    official = True

    def __init__(self, session: Session, judge, seed: int, *, accepted: frozenset = frozenset(),
                 wall_slack: float = 2.0):
        self.session, self.judge, self.seed, self.accepted = session, judge, seed, accepted
        self.wall_slack = wall_slack
        self.cpu_used = 0.0  # CPU seconds the student's calls have cost so far (measured by the cgroup)
        self.results: dict[str, QuestionResult] = {}
        self.notes: dict[str, list[str]] = {}
        self._trouble: dict[str, tuple[str, str, str]] = {}  # grade id -> (status, message, what) of a hang...

    # -- the five questions of the backend protocol (see course.exercises.checks.LocalBackend) ---------------

    def answer(self, question):
        try:
            reply = self.session.request("lookup", 30.0, name=question.answer)
        except ChannelError as exc:
            if exc.kind == "tampered":
                raise ForbiddenUse(TAMPERED, reason="flagged", line=exc.detail) from exc
            raise AnswerMissing(f"`{question.answer}` could not be looked up: {self.session.broken or exc.kind}") \
                from exc
        state = reply.get("state")
        if state == "missing":
            if question.expects == "value":
                raise AnswerMissing(f"`{question.answer}` is not set yet: give it a value in the cell above and run it")
            raise AnswerMissing(f"`{question.answer}` is not defined: run the cell that defines it "
                                "(and check it has no syntax error)")
        kind = str(reply.get("type", "?"))[:80]
        if question.expects == "function":
            if state != "function":
                raise AnswerMissing(f"`{question.answer}` should be a function, got {kind}")
            return _Answer(question.answer)
        if state == "function":
            raise AnswerMissing(f"`{question.answer}` should be a value (a number, a string, a list...), got a "
                                f"function {kind}")
        if state != "value":
            raise AnswerMissing(f"`{question.answer}` is a {kind}, which the grader cannot read: use numbers, "
                                "strings, lists, tuples, dicts or numpy arrays")
        try:
            return wire.decode(reply.get("value"))
        except wire.WireError as exc:
            raise ForbiddenUse(TAMPERED, reason="flagged", line=f"malformed value: {exc}") from exc

    def screen(self, question, obj):
        if self.session.tampered:
            verdict = ForbiddenUse(TAMPERED, reason="flagged", line=self.session.tampered)
        elif question.expects != "function":
            return None
        else:
            verdict = self.judge(question)
        if verdict is not None and verdict.reason == "flagged" and question.grade_id in self.accepted:
            self.notes.setdefault(question.grade_id, []).append(
                f"flag reviewed and accepted by the instructor ({verdict.path})")
            return None
        return verdict

    def wrap(self, question, obj):
        name, gid = question.answer, question.grade_id
        forbidden = forbidden_code(question.forbid)  # judged here: the sandbox is never told
        backend = self

        def call(*args, **kwargs):
            text = _call_text(name, args, kwargs)
            functions: list = []  # the check's own functions among the arguments: called back here
            try:
                data_args = wire.encode(list(args), callbacks=functions)
                data_kwargs = wire.encode(dict(kwargs), callbacks=functions)
            except wire.WireError as exc:  # the check passed something that is not data: the check's fault
                raise TypeError(f"the check called {name} with an argument that cannot cross the sandbox "
                                f"boundary: {exc}") from exc
            call.count += 1
            if gid in backend._trouble:
                raise StudentCallFailed(f"was not run: an earlier call {backend._trouble[gid][2]}", text)
            accounted = backend.session.cpu_accounted
            wall = question.time_limit * backend.wall_slack + 1.0 if accounted else question.time_limit
            try:
                reply = backend.session.request("call", wall, name=name, args=data_args, kwargs=data_kwargs,
                                                cpu_limit=question.time_limit if accounted else None,
                                                on_callback=lambda msg: _call_back(functions, msg))
            except ChannelError as exc:
                raise backend._call_failed(question, exc, text, wall if accounted else None) from exc
            finally:
                backend.cpu_used += backend.session.last_cpu or 0.0
            _judge_record(reply.get("reached"), forbidden)
            return backend._returned(reply, text)

        call.__name__ = name
        call.count = 0
        call.crosses_the_boundary = True
        return call

    def rng(self, question, index: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, zlib.crc32(question.grade_id.encode()), index])

    def clock(self) -> float:
        """The clock "too slow" is judged on: the sandbox's CPU time where it has a cgroup (a neighbour's
        load does not stretch it), else the wall clock."""
        return self.cpu_used if self.session.cpu_accounted else time.perf_counter()

    def clock_unit(self) -> str:
        return " of CPU time" if self.session.cpu_accounted else ""

    def publish(self, question, result: QuestionResult) -> Points:
        status, why, _ = self._trouble.get(question.grade_id, ("", "", ""))
        if why and result.status in ("failed", "partial"):
            result.status = status
            result.message = why + (f"; {result.message}" if result.message else "")
        self.results[question.grade_id] = result
        return Points(result.points, result.max_points)

    # -- replies --------------------------------------------------------------------------------

    def _call_failed(self, question, exc: ChannelError, text: str, wall: float | None = None) -> Exception:
        """What a call that got no proper reply ends in; a hang, a death or a flood also stops the question's
        further calls (each would cost a restart of the sandbox)."""
        if exc.kind == "tampered":
            return ForbiddenUse(TAMPERED, reason="flagged", line=exc.detail)
        if exc.kind == "timeout" and exc.detail == "total":
            return StudentCallFailed("was not run: the submission's total time limit was reached", text)
        if exc.kind == "dead" and exc.detail.startswith(("not run", "the sandbox did not start")):
            return StudentCallFailed(f"was not run: {exc.detail.removeprefix('not run: ')}", text)
        if exc.kind == "timeout":
            limit = f"{question.time_limit:g} s"
            if exc.detail == "cpu":
                limit += " of CPU time"
            elif wall is not None:
                limit += f" of CPU time or {wall:g} s of waiting"
            why = f"timed out after {limit} (an infinite loop?) when called as {text}"
            self._trouble[question.grade_id] = ("timed out", why, f"took longer than {limit}")
            return StudentCallFailed(f"took longer than {limit} (an infinite loop?)", text)
        if exc.kind == "too big":
            self._trouble[question.grade_id] = ("failed", "", "returned too much data")
            return StudentCallFailed(f"returned too much data ({exc.detail})", text)
        why = f"the kernel died when called as {text} (os._exit, a crash, or memory exhausted)"
        self._trouble[question.grade_id] = ("kernel died", why, "killed the sandbox")
        return StudentCallFailed("killed the sandbox (the kernel died: os._exit, a crash, or memory exhausted)", text)

    def _returned(self, reply: dict, text: str):
        outcome = reply.get("outcome")
        if outcome == "return":
            try:
                value = wire.decode(reply.get("value"))
            except wire.WireError as exc:
                raise ForbiddenUse(TAMPERED, reason="flagged", line=f"malformed data: {exc}") from exc
            mutated = reply.get("mutated") or []
            if not isinstance(mutated, list) or not all(isinstance(m, str) for m in mutated):
                raise ForbiddenUse(TAMPERED, reason="flagged", line="a malformed list of changed arguments")
            if mutated:  # the check's own arguments are untouched: they never left this process
                raise StudentCallFailed(changed_message([m[:60] for m in mutated]), text)
            return value
        if outcome == "not implemented":
            raise NotImplementedByStudent(str(reply.get("where", ""))[:100])
        if outcome == "unsendable":
            raise StudentCallFailed(f"returned {str(reply.get('error', ''))[:300]}", text)
        if outcome == "raised":
            types = reply.get("types")
            types = [str(t)[:100] for t in types[:20]] if isinstance(types, list) else []
            raise StudentError(str(reply.get("error", ""))[:500], text, types)
        raise ForbiddenUse(TAMPERED, reason="flagged", line=f"an unknown outcome {str(outcome)[:40]!r}")


def _call_back(functions: list, msg: dict) -> dict:
    """Run the check's function the student's code called, with the data it sent; the reply to send."""
    index = msg.get("callback")
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(functions):
        raise ChannelError("tampered", "a call back to a function the check did not give")
    try:
        args, kwargs = wire.decode(msg.get("args")), wire.decode(msg.get("kwargs"))
    except wire.WireError as exc:
        raise ChannelError("tampered", f"malformed data in a call back ({exc})") from exc
    if not isinstance(args, list) or not isinstance(kwargs, dict):
        raise ChannelError("tampered", "malformed arguments in a call back")
    try:
        result = functions[index](*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - told to the student's code, which called it with these values
        return {"error": f"{type(exc).__name__}: {exc}"[:500]}
    try:
        return {"result": wire.encode(result)}
    except wire.WireError as exc:
        return {"error": f"the check's function returned a value that cannot cross: {exc}"}


class _Answer:
    """What :meth:`RemoteBackend.answer` gives :class:`~course.exercises.checks.Question` for a function: its name."""

    def __init__(self, name: str):
        self.name = name
