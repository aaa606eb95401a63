"""The ``main()`` pattern of ros2/demos: init, spin, clean shutdown on Ctrl-C or SIGTERM."""
from __future__ import annotations

import signal
import sys

import rclpy
import rclpy.executors
import rclpy.signals
from rclpy.executors import ExternalShutdownException


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(node_factory, args=None, executor=None) -> int:
    """Create the node with ``node_factory()``, spin it, and shut down cleanly.

    SIGTERM is handled like Ctrl-C. A ValueError from the factory (a refused parameter)
    is printed as one line and gives exit code 2. The node may define ``close()``, called
    once before it is destroyed (e.g. to close a bag), and may end the spin itself by
    setting ``node.finished = True`` (its ``exit_code`` attribute is then returned).
    """
    # Our own handlers: the context stays valid until the node has closed its files and logged.
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    node = None
    code = 0
    try:
        node = node_factory()
        if executor is None:
            executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not getattr(node, 'finished', False):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    finally:
        # A second Ctrl-C must not interrupt the clean-up (closing a bag, say).
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    if node is not None and getattr(node, 'exit_code', 0):
        code = node.exit_code
    return code
