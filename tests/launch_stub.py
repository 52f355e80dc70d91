"""launch and launch_ros as far as flexlink.launch.py uses them, where they cannot be installed.

The classes take exactly the arguments the Jazzy classes take (keyword-only where those are,
the same names, the same type checks: looked up in ros2/launch and ros2/launch_ros), so a
launch file that would raise a TypeError on a full install raises one here. :class:`Service`
then runs a launch description as launch's LaunchService does, for the part flexlink uses:
declared arguments with their defaults and choices, OpaqueFunction, Node (started as a real
process, with the command line launch_ros builds: arguments, ``--ros-args`` ros_arguments,
then ``--ros-args -r __node:= -r __ns:=``), RegisterEventHandler with OnProcessExit (on that
action) and OnShutdown, EmitEvent(Shutdown) (SIGINT to every running process, SIGTERM after
sigterm_timeout, SIGKILL after sigkill_timeout more), EmitEvent(ShutdownProcess) (the same for
the matching processes), LogInfo, and an exception raised by an
event handler (logged, the launch shut down, return code 1).
"""

from __future__ import annotations

import inspect
import os
import signal
import subprocess
import sys
import threading
import time
import types
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any


class LaunchDescriptionEntity:
    pass


class Action(LaunchDescriptionEntity):
    def __init__(self, *, condition: Any = None) -> None:
        self.condition = condition


class Substitution:
    pass


class Event:
    pass


class BaseEventHandler:
    def __init__(self, *, matcher: Callable[[Event], bool], handle_once: bool = False) -> None:
        self.matcher = matcher
        self.handle_once = handle_once


def _text(value: Any, what: str) -> None:
    """launch's normalize_to_list_of_substitutions: text or Substitutions, nothing else."""
    items = value if isinstance(value, (list, tuple)) else [value]
    for v in items:
        if not isinstance(v, (str, Substitution)):
            raise TypeError(f"{what}: expected str or Substitution, got {type(v).__name__}")


# -- launch ------------------------------------------------------------------------------
class LaunchDescription(LaunchDescriptionEntity):
    def __init__(self, initial_entities: Iterable[LaunchDescriptionEntity] | None = None, *,
                 deprecated_reason: str | None = None) -> None:
        self.entities = list(initial_entities or [])
        for e in self.entities:
            if not isinstance(e, LaunchDescriptionEntity):
                raise TypeError(f"LaunchDescription: {e!r} is not a LaunchDescriptionEntity")


class LaunchConfiguration(Substitution):
    def __init__(self, variable_name: str, *, default: Any = None) -> None:
        _text(variable_name, "LaunchConfiguration variable_name")
        self.variable_name = variable_name
        self.default = default

    def perform(self, context: LaunchContext) -> str:
        if self.variable_name in context.launch_configurations:
            return context.launch_configurations[self.variable_name]
        if self.default is None:
            raise RuntimeError(f"launch configuration '{self.variable_name}' does not exist")
        return str(self.default)


class DeclareLaunchArgument(Action):
    def __init__(self, name: str, *, default_value: Any = None, description: str | None = None,
                 choices: list[str] | None = None, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        if default_value is not None:
            _text(default_value, f"DeclareLaunchArgument {name} default_value")
        if choices is not None:
            if len(choices) == 0:
                raise RuntimeError("Provided choices arg is empty.")
            if isinstance(default_value, str) and default_value not in choices:
                raise RuntimeError(f'Provided default_value "{default_value}" is not in '
                                   f'provided choices "{choices}".')
        self.name, self.default_value = name, default_value
        self.description, self.choices = description, choices


class OpaqueFunction(Action):
    def __init__(self, *, function: Callable, args: Iterable | None = None,
                 kwargs: dict | None = None, **kw: Any) -> None:
        super().__init__(**kw)
        if not callable(function):
            raise TypeError("OpaqueFunction expected a callable for 'function'")
        self.function, self.args, self.kwargs = function, list(args or []), dict(kwargs or {})


class RegisterEventHandler(Action):
    def __init__(self, event_handler: BaseEventHandler, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        if not isinstance(event_handler, BaseEventHandler):
            raise TypeError("RegisterEventHandler expected an event handler")
        self.event_handler = event_handler


class EmitEvent(Action):
    def __init__(self, *, event: Event, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        if not isinstance(event, Event):
            raise RuntimeError(f"EmitEvent() expected an event instance, got '{event}'.")
        self.event = event


class LogInfo(Action):
    def __init__(self, *, msg: Any, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _text(msg, "LogInfo msg")
        self.msg = msg


class Shutdown(Event):
    def __init__(self, *, reason: str = "reason not given", due_to_sigint: bool = False
                 ) -> None:
        self.reason, self.due_to_sigint = reason, due_to_sigint


class ShutdownProcess(Event):
    def __init__(self, *, process_matcher: Callable[[ExecuteProcess], bool]) -> None:
        if not callable(process_matcher):
            raise TypeError("process_matcher must be callable")
        self.process_matcher = process_matcher


class ProcessExited(Event):
    def __init__(self, *, action: ExecuteProcess, returncode: int, name: str, pid: int,
                 cmd: list[str]) -> None:
        self.action, self.returncode, self.name, self.pid, self.cmd = (
            action, returncode, name, pid, cmd)


_EXECUTE_PROCESS_KWARGS = {"shell", "sigterm_timeout", "sigkill_timeout", "emulate_tty",
                           "output", "output_format", "cached_output", "log_cmd", "on_exit",
                           "respawn", "respawn_delay", "respawn_max_retries", "cwd", "env",
                           "additional_env", "prefix", "condition", "name"}


class ExecuteProcess(Action):
    def __init__(self, *, cmd: list, sigterm_timeout: Any = "5", sigkill_timeout: Any = "5",
                 output: Any = "log", condition: Any = None, additional_env: dict | None = None,
                 **kwargs: Any) -> None:
        unknown = set(kwargs) - _EXECUTE_PROCESS_KWARGS
        if unknown:
            raise TypeError(f"ExecuteProcess got unexpected keyword argument(s) {unknown}")
        super().__init__(condition=condition)
        _text(sigterm_timeout, "sigterm_timeout")
        _text(sigkill_timeout, "sigkill_timeout")
        _text(output, "output")
        for c in cmd:
            _text(c, "cmd")
        self.cmd, self.sigterm_timeout, self.sigkill_timeout = cmd, sigterm_timeout, \
            sigkill_timeout
        self.output, self.additional_env = output, additional_env or {}
        prefix = kwargs.get("prefix")
        if prefix is not None:
            _text(prefix, "prefix")
        self.prefix = str(prefix).split() if prefix else []


class OnProcessExit(BaseEventHandler):
    def __init__(self, *, target_action: Any = None, on_exit: Any, **kwargs: Any) -> None:
        if not isinstance(target_action, (ExecuteProcess, type(None))) and \
                not callable(target_action):
            raise TypeError("action_matcher must be an 'ExecuteProcess' instance or a callable")
        if not callable(on_exit):
            items = on_exit if isinstance(on_exit, Iterable) else [on_exit]
            for e in items:
                if not isinstance(e, LaunchDescriptionEntity):
                    raise TypeError("expected all items in 'on_event' iterable to be of type "
                                    "'LaunchDescriptionEntity'")
        elif len(inspect.signature(on_exit).parameters) != 2:
            raise TypeError("on_exit callable must take (event, context)")

        def matcher(event: Event) -> bool:
            if not isinstance(event, ProcessExited):
                return False
            if callable(target_action) and not isinstance(target_action, ExecuteProcess):
                return target_action(event.action)
            return target_action is None or event.action is target_action

        super().__init__(matcher=matcher, **kwargs)
        self.on_exit = on_exit

    def handle(self, event: Event, context: LaunchContext) -> Any:
        return self.on_exit(event, context) if callable(self.on_exit) else self.on_exit


class OnShutdown(BaseEventHandler):
    def __init__(self, *, on_shutdown: Any, **kwargs: Any) -> None:
        super().__init__(matcher=lambda e: isinstance(e, Shutdown), **kwargs)
        self.on_shutdown = on_shutdown

    def handle(self, event: Event, context: LaunchContext) -> Any:
        return self.on_shutdown(event, context) if callable(self.on_shutdown) \
            else self.on_shutdown


# -- launch_ros --------------------------------------------------------------------------
class Node(ExecuteProcess):
    def __init__(self, *, executable: Any, package: Any = None, name: Any = None,
                 namespace: Any = None, exec_name: Any = None, parameters: Any = None,
                 remappings: Any = None, ros_arguments: Iterable | None = None,
                 arguments: Iterable | None = None, **kwargs: Any) -> None:
        for what, v in (("executable", executable), ("package", package), ("name", name),
                        ("namespace", namespace), ("exec_name", exec_name)):
            if v is not None:
                _text(v, f"Node {what}")
        if parameters is not None and not isinstance(parameters, list):
            raise TypeError("Node parameters must be a list")
        cmd: list = [executable, *(arguments or [])]
        if ros_arguments is not None:
            cmd += ["--ros-args", *ros_arguments]
        super().__init__(cmd=cmd, **kwargs)
        self.package, self.executable, self.node_name = package, executable, name
        self.namespace, self.exec_name = namespace, exec_name
        if parameters:
            raise NotImplementedError("the stub passes parameters by ros_arguments only")


# -- the service -------------------------------------------------------------------------
class LaunchContext:
    def __init__(self, configurations: dict[str, str]) -> None:
        self.launch_configurations = dict(configurations)
        self.is_shutdown = False


def _find(package: str, executable: str) -> str:
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        path = Path(prefix) / "lib" / package / executable
        if prefix and path.is_file():
            return str(path)
    raise RuntimeError(f"executable '{executable}' not found on the libexec directory of "
                       f"package '{package}'")


class Service:
    """LaunchService.run() for these classes: real processes, events, return code."""

    def __init__(self, description: LaunchDescription, arguments: dict[str, str],
                 env: dict[str, str], timeout: float = 120.0) -> None:
        self.description, self.arguments, self.env = description, arguments, env
        self.timeout = timeout
        self.context = LaunchContext(arguments)
        self.handlers: list[BaseEventHandler] = []
        self.running: dict[Node, tuple[subprocess.Popen, float | None]] = {}
        self.lines: list[str] = []
        self.return_code = 0
        self.started: list[list[str]] = []

    def log(self, text: str) -> None:
        self.lines.append(text + "\n")

    def run(self) -> int:
        declared = {}
        try:
            for e in self.description.entities:
                if isinstance(e, DeclareLaunchArgument):
                    declared[e.name] = e
            unknown = set(self.arguments) - set(declared)
            if unknown:
                raise RuntimeError(f"undeclared launch argument(s) {sorted(unknown)}")
            self.visit(self.description.entities)
        except Exception as e:  # launch: "Caught exception in launch", shut down, exit 1
            self.fail(e)
        end = time.monotonic() + self.timeout
        while self.running:
            for node, (proc, _) in list(self.running.items()):
                if proc.poll() is not None:
                    del self.running[node]
                    self.emit(ProcessExited(action=node, returncode=proc.returncode,
                                            name=str(node.exec_name), pid=proc.pid,
                                            cmd=[str(c) for c in node.cmd]))
            self.escalate()
            if time.monotonic() > end and not self.context.is_shutdown:
                self.log("[stub] timeout: the launch did not end by itself")
                self.return_code = 124
                self.shutdown(Shutdown(reason="timeout"))
            time.sleep(0.05)
        return self.return_code

    def fail(self, e: BaseException) -> None:
        self.log(f"[ERROR] [launch]: Caught exception in launch (see debug for traceback): {e}")
        self.return_code = 1
        self.shutdown(Shutdown(reason=str(e)))

    def visit(self, entities: Any) -> None:
        if entities is None:
            return
        if not isinstance(entities, (list, tuple)):
            entities = [entities]
        for e in entities:
            if not isinstance(e, LaunchDescriptionEntity):
                raise RuntimeError(f"expected a LaunchDescriptionEntity, got '{e}'")
            if isinstance(e, DeclareLaunchArgument):
                if e.name not in self.context.launch_configurations:
                    if e.default_value is None:
                        raise RuntimeError(f'Required launch argument "{e.name}" was not '
                                           "provided.")
                    self.context.launch_configurations[e.name] = e.default_value
                value = self.context.launch_configurations[e.name]
                if e.choices is not None and value not in e.choices:
                    raise RuntimeError(f'Argument "{e.name}" provided value "{value}" is not '
                                       f"valid. Valid options are: {e.choices}")
            elif isinstance(e, OpaqueFunction):
                self.visit(e.function(self.context, *e.args, **e.kwargs))
            elif isinstance(e, RegisterEventHandler):
                self.handlers.append(e.event_handler)
            elif isinstance(e, EmitEvent):
                self.emit(e.event)
            elif isinstance(e, LogInfo):
                self.log(f"[INFO] [launch.user]: {e.msg}")
            elif isinstance(e, Node):
                self.start(e)
            else:
                raise NotImplementedError(f"the stub does not run {type(e).__name__}")

    def start(self, node: Node) -> None:
        if self.context.is_shutdown:
            return
        cmd = [*node.prefix, _find(str(node.package), str(node.executable)),
               *map(str, node.cmd[1:])]
        ros = []
        if node.node_name is not None:
            ros += ["-r", f"__node:={node.node_name}"]
        if node.namespace is not None:
            ns = str(node.namespace)
            ros += ["-r", f"__ns:={ns if ns.startswith('/') else '/' + ns}"]
        if ros:
            cmd += ["--ros-args", *ros]
        self.started.append(cmd)
        proc = subprocess.Popen(cmd, env={**self.env, **node.additional_env},
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                errors="replace", start_new_session=True)
        label = f"{node.exec_name or node.executable}-{len(self.started)}"
        threading.Thread(target=self._read, args=(proc, label), daemon=True).start()
        self.running[node] = (proc, None)

    def _read(self, proc: subprocess.Popen, label: str) -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            self.lines.append(f"[{label}] {line}")

    def emit(self, event: Event) -> None:
        if isinstance(event, Shutdown):
            self.shutdown(event)
            return
        if isinstance(event, ShutdownProcess):
            self.stop([node for node in self.running if event.process_matcher(node)])
        for h in list(self.handlers):
            if h.matcher(event):
                try:
                    self.visit(h.handle(event, self.context))
                except Exception as e:
                    self.fail(e)

    def shutdown(self, event: Shutdown) -> None:
        if self.context.is_shutdown:
            return
        self.context.is_shutdown = True
        for h in list(self.handlers):
            if h.matcher(event):
                self.visit(h.handle(event, self.context))
        self.stop(list(self.running))

    def stop(self, nodes: list[Node]) -> None:
        """ExecuteProcess's shutdown: SIGINT, then the escalation timers."""
        now = time.monotonic()
        for node in nodes:
            proc, since = self.running[node]
            if proc.poll() is None and since is None:
                proc.send_signal(signal.SIGINT)
                self.running[node] = (proc, now)

    def escalate(self) -> None:
        now = time.monotonic()
        for node, (proc, since) in self.running.items():
            if since is None or proc.poll() is not None:
                continue
            term, kill = float(node.sigterm_timeout), float(node.sigkill_timeout)
            if now - since > term + kill:
                proc.kill()
            elif now - since > term:
                proc.send_signal(signal.SIGTERM)


def modules() -> dict[str, types.ModuleType]:
    """sys.modules entries: launch, launch.actions, ..., launch_ros.actions."""
    def module(name: str, **names: Any) -> types.ModuleType:
        m = types.ModuleType(name)
        m.__dict__.update(names)
        return m

    return {
        "launch": module("launch", LaunchDescription=LaunchDescription,
                         LaunchContext=LaunchContext),
        "launch.actions": module("launch.actions", DeclareLaunchArgument=DeclareLaunchArgument,
                                 EmitEvent=EmitEvent, LogInfo=LogInfo,
                                 OpaqueFunction=OpaqueFunction,
                                 RegisterEventHandler=RegisterEventHandler,
                                 ExecuteProcess=ExecuteProcess),
        "launch.event_handlers": module("launch.event_handlers", OnProcessExit=OnProcessExit,
                                        OnShutdown=OnShutdown),
        "launch.events": module("launch.events", Shutdown=Shutdown),
        "launch.events.process": module("launch.events.process",
                                        ShutdownProcess=ShutdownProcess),
        "launch.substitutions": module("launch.substitutions",
                                       LaunchConfiguration=LaunchConfiguration),
        "launch_ros": module("launch_ros"),
        "launch_ros.actions": module("launch_ros.actions", Node=Node),
    }


def load(path: Path, monkeypatch: Any) -> types.ModuleType:
    """The launch file as a module, importing these stubs as launch and launch_ros."""
    for name, m in modules().items():
        monkeypatch.setitem(sys.modules, name, m)
    source = path.read_text(encoding="utf-8")
    mod = types.ModuleType("flexlink_launch_file")
    mod.__file__ = str(path)
    exec(compile(source, str(path), "exec"), mod.__dict__)
    return mod
