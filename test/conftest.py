"""Test tiers: every test is in the full suite (`make test`); markers select the fast tier.

* ``ros``: starts ROS 2 nodes as processes (or in-process executors) or runs the run scripts;
  every test of the files in ``ROS_FILES``.
* ``slow``: a single test that takes more than about two seconds on the 2-core machine (the
  long validation cases, the Dask cluster start-up).

``make test-fast`` runs ``-m "not ros and not slow"``: the unit tests and the physics truths, in
under a minute. The tiers are assigned here, in one list, rather than in each file.
"""
from __future__ import annotations

import pytest

ROS_FILES = frozenset({
    "test_bad_input.py", "test_flight_computer.py", "test_nodes_lockstep.py", "test_nodes_realtime.py",
    "test_nodes_sensor.py", "test_nodes_torque_check.py", "test_recorder.py", "test_reference_preview.py",
    "test_replay.py", "test_ros_env.py", "test_intruders.py", "test_network_flight_computer.py", "test_wire_format.py", "test_ros_packages.py", "test_node_parameters.py", "test_own_spacecraft.py", "test_shipped_example.py", "test_script_killed.py",
    "test_faults.py", "test_bag_recovery.py", "test_long_run_memory.py",
    "test_markers_bag.py",
})
# (file, test name prefix): measured above ~2 s with `pytest --durations`
SLOW_TESTS = frozenset({
    ("test_campaign.py", "test_same_subset_on_a_dask_local_cluster"),
    ("test_campaign.py", "test_two_run_subset_on_a_local_pool"),
    ("test_campaign.py", "test_unreachable_scheduler_is_a_named_error"),
    ("test_validation_suite.py", "test_validation_case[bdf_cross_check]"),
    ("test_validation_suite.py", "test_validation_case[spin_up_beam]"),
    ("test_validation_suite.py", "test_validation_case[flexible_spin_conservation]"),
    ("test_batch_runner.py", "test_batch_run_writes_all_files"),
    ("test_architecture.py", "test_controller_node_imports_no_engine_module"),
    ("test_architecture.py", "test_installed_package_ships_the_builtin_models"),
    ("test_rigid_limit.py", "test_stiff_appendages_converge"),
    ("test_long_run_memory.py", "test_long_stack_run"),
    ("test_html_report.py", "test_600_s_at_1_khz_report"),
    ("test_html_report.py", "test_report_renders_in_a_headless_browser"),
    ("test_html_report.py", "test_decimated_report_in_the_browser"),
    ("test_momentum_braking.py", "test_reduced_flexible_detumbling"),
    ("test_momentum_braking.py", "test_bound_holds_for_the_law_on_the_rigid_stack"),
    ("test_momentum_braking.py", "test_torque_is_ramped_and_stays_in_the_box"),
    ("test_momentum_braking.py", "test_braking_ends_in_two_half_steps"),
    ("test_momentum_braking.py", "test_stack_panel_frequencies_come_from_the_model"),
})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        name = item.path.name
        if name in ROS_FILES:
            item.add_marker(pytest.mark.ros)
        if any(name == file and item.name.startswith(prefix) for file, prefix in SLOW_TESTS):
            item.add_marker(pytest.mark.slow)


def pytest_collection_finish(session: pytest.Session) -> None:
    """Before any bench run starts, compile the kernels into numba's cache (support/kernel_cache.py:
    on a fresh clone, runs started side by side each compiled them at once and timed out). Then start
    the 600 s stack run of test_long_run_memory in the background when that test is selected: its
    wall time, mostly waiting, then overlaps the other tests (ros_helpers/long_stack_run.py)."""
    import sys
    from pathlib import Path

    if any(item.path.name in ROS_FILES for item in session.items):
        sys.path.insert(0, str(Path(__file__).parent / "support"))
        import kernel_cache

        seconds = kernel_cache.warm()
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            reporter.write_line(f"engine kernels in numba's cache ({seconds:.1f} s)")
    if any(item.path.name == "test_long_run_memory.py" for item in session.items):
        import tempfile

        sys.path.insert(0, str(Path(__file__).parent / "ros_helpers"))
        import long_stack_run

        long_stack_run.start(Path(tempfile.mkdtemp(prefix="ffr-long-stack-")))


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Stop the background stack run if the session ends before its test waited for it (-x, Ctrl-C)."""
    import sys

    module = sys.modules.get("long_stack_run")
    if module is not None:
        module.stop()
