#!/usr/bin/env python3
"""Aviary state listener: a Python process on a run's iceoryx2 bus.

It subscribes to one vehicle's `State` and to the run clock, blocks on their event
services in a WaitSet, announces readiness, and, as a lockstep participant, acknowledges
each clock frame once it has consumed everything published before it. It exits 0 after
the final clock (or on SIGINT/SIGTERM) with a one-line summary on stderr.

The message classes come from the generated module `aviary_msgs` (`aviary interfaces
--python`), looked up in `--msgs-dir`, `$AVIARY_MSGS_DIR` or this file's directory.

Environment (set by the supervisor): AVIARY_RUN, AVIARY_PROCESS, AVIARY_PROCESS_ID,
AVIARY_LOCKSTEP ("1": participant), AVIARY_SCENARIO. Exit codes: 0 done, 1 runtime
failure, 2 bad input (arguments, environment, missing run or service, layout mismatch).
"""

import argparse
import importlib
import json
import os
import pathlib
import signal
import sys
import tomllib

import iceoryx2 as iox2

PROG = "state_listener"
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class BadInputError(Exception):
    """Arguments, environment or the run do not allow starting (exit 2)."""


class Settings:
    """What this process does, from the command line and the environment."""

    def __init__(self, args: argparse.Namespace, env: dict):
        self.run = args.run or env.get("AVIARY_RUN", "")
        if not self.run:
            raise BadInputError("no run: pass --run NAME or set AVIARY_RUN")
        self.process = env.get("AVIARY_PROCESS", PROG)
        self.process_id = _int_env(env, "AVIARY_PROCESS_ID")
        lockstep = env.get("AVIARY_LOCKSTEP", "0")
        if lockstep not in ("0", "1"):
            raise BadInputError(f'AVIARY_LOCKSTEP is "{lockstep}", expected "0" or "1"')
        self.lockstep = lockstep == "1"
        if self.lockstep and self.process_id is None:
            raise BadInputError("AVIARY_LOCKSTEP=1 needs AVIARY_PROCESS_ID")
        self.scenario = env.get("AVIARY_SCENARIO")
        self.vehicle = args.vehicle
        if self.vehicle < 0:
            raise BadInputError(f"--vehicle {self.vehicle}: must be >= 0")
        self.out = args.out
        self.count_only = args.count_only
        self.idle_timeout = args.idle_timeout
        if self.scenario:
            vehicles = _scenario_vehicles(self.scenario)
            if self.vehicle >= vehicles:
                raise BadInputError(
                    f"--vehicle {self.vehicle}: the scenario {self.scenario} has "
                    f"{vehicles} vehicle(s)"
                )


def _int_env(env: dict, name: str):
    """An optional integer environment variable."""
    value = env.get(name)
    if value is None or value == "":
        return None
    try:
        return int(value)
    except ValueError:
        raise BadInputError(f'{name} is "{value}", expected an integer') from None


def _scenario_vehicles(path: str) -> int:
    """Number of `[[vehicles]]` in the effective scenario."""
    try:
        with open(path, "rb") as f:
            scenario = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise BadInputError(f"AVIARY_SCENARIO {path}: {e}") from None
    vehicles = scenario.get("vehicles", [])
    return len(vehicles) if isinstance(vehicles, list) else 0


def parse_args(argv: list) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("--run", help="run name (default: $AVIARY_RUN)")
    p.add_argument("--vehicle", type=int, default=0, help="vehicle index (default 0)")
    p.add_argument("--out", help="write one JSON line per received State to this file")
    p.add_argument(
        "--count-only",
        action="store_true",
        help="print no line per State, only the summary",
    )
    p.add_argument(
        "--msgs-dir",
        default=os.environ.get("AVIARY_MSGS_DIR") or str(pathlib.Path(__file__).parent),
        help="directory of the generated aviary_msgs.py "
        "(default: $AVIARY_MSGS_DIR, else this file's directory)",
    )
    p.add_argument(
        "--idle-timeout",
        type=float,
        default=0.0,
        metavar="S",
        help="fail when nothing arrives for S seconds (default 0: wait forever)",
    )
    return p.parse_args(argv)


def load_msgs(directory: str):
    """Imports the generated `aviary_msgs` from `directory`."""
    if not (pathlib.Path(directory) / "aviary_msgs.py").is_file():
        raise BadInputError(
            f"no aviary_msgs.py in {directory}: generate it with "
            f"`aviary interfaces --python > {directory}/aviary_msgs.py`"
        )
    sys.path.insert(0, directory)
    try:
        return importlib.import_module("aviary_msgs")
    except ImportError as e:
        raise BadInputError(
            f"{directory}/aviary_msgs.py: {e} (regenerate it)"
        ) from None
    finally:
        sys.path.remove(directory)


class Stop:
    """Set by SIGINT/SIGTERM before iceoryx2's WaitSet takes the signals over."""

    requested = False

    @classmethod
    def install(cls) -> None:
        def handler(_signum, _frame):
            cls.requested = True

        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)


class Bus:
    """The process's iceoryx2 node in the run and its ports (opened, never created)."""

    def __init__(self, msgs, settings: Settings):
        self.msgs = msgs
        self.run = settings.run
        root = msgs.root_path(settings.run)
        if not os.path.isdir(root):
            raise BadInputError(
                f"no run `{settings.run}`: {root} does not exist (is it running?)"
            )
        try:
            config = iox2.config.default()
            config.global_cfg.prefix = iox2.FileName.new(msgs.shm_prefix(settings.run))
            config.global_cfg.root_path = iox2.Path.new(root)
            name = iox2.NodeName.new(settings.process)
        except iox2.SemanticStringError as e:
            raise BadInputError(
                f"run `{settings.run}` / process `{settings.process}`: {e!r}"
            ) from None
        self.node = (
            iox2.NodeBuilder.new()
            .name(name)
            .config(config)
            .create(iox2.ServiceType.Ipc)
        )
        self.ports = []  # deleted in reverse order by close()

    def _keep(self, port):
        self.ports.append(port)
        return port

    def _name(self, rel: str):
        name = self.msgs.topic(self.run, rel)
        try:
            return iox2.ServiceName.new(name)
        except iox2.SemanticStringError as e:
            raise BadInputError(f"invalid service name `{name}`: {e!r}") from None

    def pubsub(self, rel: str, cls, hint: str):
        """Opens the existing publish-subscribe service `rel` of payload `cls`."""
        try:
            return (
                self.node.service_builder(self._name(rel)).publish_subscribe(cls).open()
            )
        except iox2.PublishSubscribeOpenError as e:
            raise BadInputError(
                _open_error(self.msgs.topic(self.run, rel), cls, e, hint)
            ) from None

    def event(self, rel: str, hint: str):
        """Opens the existing event service `rel`."""
        try:
            return self.node.service_builder(self._name(rel)).event().open()
        except iox2.EventOpenError as e:
            raise BadInputError(
                _open_error(self.msgs.topic(self.run, rel), None, e, hint)
            ) from None

    def subscriber(self, rel: str, cls, hint: str):
        """Subscriber (buffer as large as the service allows) and listener of `rel`.

        The listener is created first: notifications sent before it exists are lost.
        """
        listener = self._keep(self.event(rel, hint).listener_builder().create())
        service = self.pubsub(rel, cls, hint)
        buffer = service.static_config.subscriber_max_buffer_size
        sub = self._keep(service.subscriber_builder().buffer_size(buffer).create())
        return sub, listener

    def publisher(self, rel: str, cls, hint: str):
        """Publisher and notifier of `rel`."""
        pub = self._keep(self.pubsub(rel, cls, hint).publisher_builder().create())
        notifier = self._keep(self.event(rel, hint).notifier_builder().create())
        return pub, notifier

    def notifier(self, rel: str, hint: str):
        """Notifier of the plain event service `rel`."""
        return self._keep(self.event(rel, hint).notifier_builder().create())

    def close(self) -> None:
        """Drops every port, then the node."""
        while self.ports:
            self.ports.pop().delete()
        self.node = None


def _open_error(name: str, cls, error: Exception, hint: str) -> str:
    """A clear message for a failed `open()`; `hint` says what usually causes a miss."""
    reason = error.args[0] if error.args else repr(error)
    if "DoesNotExist" in str(reason):
        return f"service `{name}` does not exist ({hint})"
    if cls is not None and "IncompatibleTypes" in str(reason):
        return (
            f"service `{name}` does not carry {cls.type_name()} of {cls.SIZE} bytes: "
            "aviary_msgs.py is out of date, regenerate it"
        )
    return f"cannot open service `{name}`: {reason}"


class Listener:
    """What the process has seen: states, clocks, sequence gaps, acknowledgements."""

    def __init__(self, msgs, settings: Settings, out):
        self.msgs = msgs
        self.settings = settings
        self.out = out
        self.states = 0
        self.first_frame = None
        self.last_frame = None
        self.first_seq = None
        self.last_seq = None
        self.gaps = 0
        self.last_clock = None
        self.final = False
        self.acks = 0

    def on_state(self, s) -> None:
        """Counts one State, checks its sequence number, writes and prints it."""
        h = s.header
        self.states += 1
        if self.first_frame is None:
            self.first_frame = h.frame
        self.last_frame = h.frame
        if self.first_seq is None:
            self.first_seq = h.seq
        if self.last_seq is not None and h.seq > self.last_seq + 1:
            self.gaps += h.seq - self.last_seq - 1
        self.last_seq = h.seq
        position = list(s.position)
        if self.out is not None:
            line = {
                "frame": h.frame,
                "seq": h.seq,
                "stamp_ns": h.stamp_ns,
                "position": position,
            }
            self.out.write(json.dumps(line) + "\n")
        if not self.settings.count_only and self.out is None:
            x, y, z = position
            print(
                f"frame {h.frame} seq {h.seq} t {h.stamp_ns * 1e-9:.3f} s "
                f"position ({x:.3f}, {y:.3f}, {z:.3f}) m"
            )

    def on_clock(self, c) -> None:
        """Remembers the latest clock and whether it is the final one."""
        self.last_clock = c
        self.final = self.final or bool(c.flags & self.msgs.CLOCK_FINAL)

    def ack(self, clock):
        """The acknowledgement of clock frame `clock.header.frame`."""
        msgs = self.msgs
        ack = msgs.Ack()
        ack.header.stamp_ns = clock.header.stamp_ns
        ack.header.frame = clock.header.frame
        ack.header.seq = self.acks
        ack.header.vehicle = msgs.RUN_LEVEL
        ack.header.frame_id = msgs.frame_id.WORLD
        ack.messages = self.states
        ack.bytes = 0
        self.acks += 1
        return ack

    def summary(self, how: str) -> str:
        """The one-line summary printed at exit; `how` says how the run ended."""
        frames = (
            f"frames {self.first_frame}..{self.last_frame}, seq {self.first_seq}.."
            f"{self.last_seq}"
            if self.first_frame is not None
            else "no frames"
        )
        clock = self.last_clock.header.frame if self.last_clock is not None else None
        return (
            f"{PROG} ({self.settings.process}, run {self.settings.run}, vehicle "
            f"{self.settings.vehicle}): {self.states} states, {frames}, "
            f"{self.gaps} seq gaps, last clock {clock}, {self.acks} acks; {how}"
        )


def drain(sub, cls, on_message) -> None:
    """Receives every pending sample of `sub`, copied out of shared memory."""
    while True:
        sample = sub.receive()
        if sample is None:
            return
        message = cls.from_buffer_copy(sample.payload().contents)
        sample.delete()  # give the slot back at once (borrowed samples are few)
        on_message(message)


def serve(bus: Bus, msgs, settings: Settings, listener: Listener) -> str:
    """Runs until the final clock or a termination request; returns how it ended."""
    v = settings.vehicle
    state_sub, state_listener = bus.subscriber(
        f"v{v}/state", msgs.State, f"has the run a vehicle {v}?"
    )
    clock_sub, clock_listener = bus.subscriber(
        "clock", msgs.Clock, "is the sim running?"
    )
    ack_pub = ack_notifier = None
    if settings.lockstep:
        ack_pub, ack_notifier = bus.publisher(
            f"proc/{settings.process}/ack",
            msgs.Ack,
            f"the supervisor creates it for lockstep participant `{settings.process}`",
        )
    ready = None
    if settings.process_id is not None:
        ready = bus.notifier(
            "ready", "the supervisor creates it before starting processes"
        )

    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    guards = [
        waitset.attach_notification(state_listener),
        waitset.attach_notification(clock_listener),
    ]
    try:
        if ready is not None:
            ready.notify_with_custom_event_id(iox2.EventId.new(settings.process_id))
        timeout = iox2.Duration.from_secs_f64(settings.idle_timeout or 365 * 86400.0)
        while not Stop.requested:
            woken, result = waitset.wait_and_process_with_timeout(timeout)
            if result in (
                iox2.WaitSetRunResult.TerminationRequest,
                iox2.WaitSetRunResult.Interrupt,
            ):
                return "terminated by signal"
            if not woken:
                if settings.idle_timeout:
                    raise RuntimeError(f"nothing arrived for {settings.idle_timeout} s")
                continue
            # Consume the notifications first, then drain: a message sent after the
            # drain then wakes the next wait. The clock before the states: everything
            # published before the latest clock is then in the state buffer.
            state_listener.try_wait()
            clock_listener.try_wait()
            clocks_before = listener.last_clock
            drain(clock_sub, msgs.Clock, listener.on_clock)
            drain(state_sub, msgs.State, listener.on_state)
            new_clock = listener.last_clock is not clocks_before
            if ack_pub is not None and new_clock:
                ack_pub.send_copy(listener.ack(listener.last_clock))
                ack_notifier.notify()
            if listener.final:
                return "final clock"
        return "terminated by signal"
    finally:
        for guard in guards:
            guard.delete()
        waitset.delete()


def main(argv: list) -> int:
    Stop.install()
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    try:
        args = parse_args(argv)
        settings = Settings(args, dict(os.environ))
        msgs = load_msgs(args.msgs_dir)
        out = open(settings.out, "w", encoding="utf-8") if settings.out else None
    except (BadInputError, OSError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    listener = Listener(msgs, settings, out)
    bus = None
    try:
        bus = Bus(msgs, settings)
        how = serve(bus, msgs, settings, listener)
    except BadInputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:  # iceoryx2 errors: report, exit 1
        print(f"{PROG}: error: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if bus is not None:
            bus.close()
        if out is not None:
            out.close()
    print(listener.summary(how), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
