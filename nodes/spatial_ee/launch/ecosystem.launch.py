"""An experiment as the ROS 2 ecosystem, started by `ros2 launch`.

    ros2 launch spatial_ee ecosystem.launch.py config:=configs/quickstart.yaml \
        [seed:=N] [out:=DIR] [controllers:=M] [lockstep:=batched|per-robot] \
        [set:="KEY=VALUE KEY=VALUE"]

The same node set with the same arguments as launch_scripts/ecosystem.sh
(the main way to run the ecosystem; it also records bags, serves Foxglove,
resumes runs and takes external slots): one physics_node first, and once
it serves, M controller_node processes and the evolution_manager, which
writes the run's records into `out` (default runs/<config>-<time>/). The
records equal those of `spatial-ee run` on the same config and seed. The
launch ends when the manager does, with status 0 when the manager
succeeded and 1 when it failed, when the physics node dies before the run
is done or is not serving within 120 s. A controller process that dies is
restarted, at most 3 times each. Discovery is localhost-only unless
ROS_AUTOMATIC_DISCOVERY_RANGE or ROS_LOCALHOST_ONLY=0 says otherwise;
ROS_DOMAIN_ID is honoured. Relative paths are taken from the folder
`ros2 launch` runs in.
"""

import os
import re
import time
from pathlib import Path

from ament_index_python.packages import get_package_prefix
from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument, EmitEvent, ExecuteProcess, OpaqueFunction, RegisterEventHandler,
    TimerAction)
from launch.event_handlers import OnProcessExit, OnProcessIO, OnShutdown
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration

ARGUMENTS = [
    ('config', '', 'the experiment config (YAML file)'),
    ('seed', '', "overrides the config's seed (a non-negative integer)"),
    ('out', '', 'the run folder (default runs/<config name>-<date>-<time>)'),
    ('controllers', '2', 'controller_node processes (slot k belongs to process k mod M)'),
    ('lockstep', 'batched', 'batched (the /lockstep/* topics) or per-robot (each robot\'s own topics)'),
    ('set', '', 'config overrides KEY=VALUE, separated by spaces'),
]

# The physics node's log line once it serves windows and evaluations: only
# then do the others start, so they never join another run's physics node.
SERVING = b'serving evaluations and windows'
# How long the physics node has to get there (as in ecosystem.sh).
SERVING_WITHIN_S = 120.0


class LaunchArgumentError(ValueError):
    """A launch argument with a value the ecosystem cannot take."""


def _arguments(context):
    values = {name: LaunchConfiguration(name).perform(context).strip() for name, _, _ in ARGUMENTS}
    if not values['config']:
        raise LaunchArgumentError('config:= is required (an experiment config, e.g. configs/quickstart.yaml)')
    config = Path(values['config']).expanduser()
    if not config.is_file():
        raise LaunchArgumentError(f"config:={values['config']}: no such file")
    digits = re.compile('[0-9]+')
    seed = values['seed']
    if seed and not digits.fullmatch(seed):
        raise LaunchArgumentError(f'seed:={seed}: must be a non-negative integer')
    controllers = values['controllers']
    if not digits.fullmatch(controllers) or int(controllers) < 1:
        raise LaunchArgumentError(f'controllers:={controllers}: must be a positive integer')
    lockstep = values['lockstep']
    if lockstep not in ('batched', 'per-robot'):
        raise LaunchArgumentError(f'lockstep:={lockstep}: must be batched or per-robot')
    sets = []
    for item in values['set'].split():
        if '=' not in item:
            raise LaunchArgumentError(f'set:={values["set"]}: {item!r} is not KEY=VALUE')
        sets += ['--set', item]
    if seed:
        sets += ['--set', f'seed={seed}']
    out = values['out'] or f"runs/{config.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    return config.resolve(), sets, str(Path(out).expanduser().resolve()), int(controllers), lockstep


def _discovery_env():
    """Localhost-only discovery unless the environment says otherwise."""
    if not os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE') and os.environ.get('ROS_LOCALHOST_ONLY', '1') == '1':
        return {'ROS_LOCALHOST_ONLY': '1', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    return {}


def _fail(why):
    def raise_it(_context):
        raise RuntimeError(why)
    return OpaqueFunction(function=raise_it)


def _node(executable, arguments, name, **options):
    """A node of this package as a process (launch_ros's Node action needs
    composition_interfaces, which PyPI's Jazzy wheels lack; the nodes take
    their names from their own arguments)."""
    program = os.path.join(get_package_prefix('spatial_ee'), 'lib', 'spatial_ee', executable)
    return ExecuteProcess(
        cmd=[program, *arguments], name=name, additional_env=_discovery_env(), **options)


def _ecosystem(context):
    config, sets, out, controllers, lockstep = _arguments(context)
    common = ['--config', str(config), *sets, '--lockstep', lockstep]
    physics = _node('physics_node', common, 'physics_node', output='own_log')
    manager = _node(
        'evolution_manager',
        [str(config), '--out', out, '--processes', str(controllers), *sets,
         '--lockstep', lockstep],
        'evolution_manager', output='screen')
    workers = [
        _node(
            'controller_node',
            [*common, '--process', str(p), '--processes', str(controllers)],
            f'controller_node_{p}', output='own_log', respawn=True, respawn_max_retries=3)
        for p in range(controllers)
    ]
    # started: the others are up; done: the manager ended; stopping: the
    # launch shuts down (Ctrl-C, or after the manager), so exits are expected.
    state = {'started': False, 'done': False, 'stopping': False}

    def on_physics_output(event):
        if state['started'] or SERVING not in event.text:
            return None
        state['started'] = True
        return [*workers, manager]

    def on_manager_exit(event, _context):
        state['done'] = True
        if state['stopping']:
            return None
        if event.returncode != 0:
            return [_fail(f'evolution_manager failed with status {event.returncode}; the run folder: {out}')]
        return [EmitEvent(event=Shutdown(reason=f'the run is done; its records are in {out}'))]

    def on_physics_exit(event, _context):
        if state['done'] or state['stopping']:
            return None
        return [_fail(f'physics_node exited with status {event.returncode} before the run was done')]

    def on_shutdown(_event, _context):
        state['stopping'] = True

    def check_serving(_context):
        if not state['started'] and not state['stopping']:
            raise RuntimeError(
                f'physics_node is not serving after {SERVING_WITHIN_S:.0f} s; its log is in the '
                'launch\'s log folder')

    return [
        RegisterEventHandler(OnProcessIO(target_action=physics, on_stderr=on_physics_output)),
        RegisterEventHandler(OnProcessExit(target_action=manager, on_exit=on_manager_exit)),
        RegisterEventHandler(OnProcessExit(target_action=physics, on_exit=on_physics_exit)),
        RegisterEventHandler(OnShutdown(on_shutdown=on_shutdown)),
        physics,
        TimerAction(period=SERVING_WITHIN_S, actions=[OpaqueFunction(function=check_serving)]),
    ]


def generate_launch_description():
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, default, text in ARGUMENTS),
        OpaqueFunction(function=_ecosystem),
    ])
