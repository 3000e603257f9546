"""A test-side ROS 2 node in its own context and domain, spun by a background thread: the common part of the
listeners and peers of the node tests (tests/test_ros2_node.py, tests/test_autopilot.py, tests/test_tf_wire.py).
A subclass creates its subscriptions and publishers on self.node in its own __init__ after calling RosPeer's, then
calls self.spin()."""

import threading
import time


def kill_and_close(proc, peer):
    """The end of a node test, whatever happened: the node process killed if it still runs (and reaped), the peer
    closed."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    peer.close()


class RosPeer:
    def __init__(self, domain, name, lock=None):
        import rclpy
        from rclpy.context import Context

        self.rclpy = rclpy
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.lock = lock if lock is not None else threading.Lock()

    def spin(self):
        """Start the background executor (after the subscriptions exist)."""
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def wait_for(self, cond, timeout, what):
        """Until cond() (called under the lock) is true; AssertionError naming `what` (a string or a callable
        giving one) after `timeout` seconds."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            with self.lock:
                if cond():
                    return
            time.sleep(0.02)
        raise AssertionError(f"timed out after {timeout} s waiting for {what() if callable(what) else what}")

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.ctx)
        self.thread.join(timeout=2.0)
