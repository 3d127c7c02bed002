"""Settings of a loop process that keep its ticks regular: the garbage collector after start-up."""
from __future__ import annotations

import gc


def freeze_startup_objects() -> None:
    """Collect once, then keep every object alive after start-up out of later collections.

    A node imports numpy, scipy, numba and rclpy and builds its model before the loop: hundreds of
    thousands of long-lived objects. Python's cyclic collector walks all of them in each full
    collection, a pause of tens of ms in the middle of a tick. ``gc.freeze`` moves them to a
    permanent generation that collections skip; the loop itself allocates few objects that
    survive, so its collections stay short.
    """
    gc.collect()
    gc.freeze()
