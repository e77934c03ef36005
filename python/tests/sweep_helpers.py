"""A task for test_core_sweep.py that raises for one task index (importable
by the Dask workers: CTest puts python/tests on their PYTHONPATH)."""
from aimppi import sweep


def failing_task(argv, index, model=None, settings_id=None):
    if index == 1:
        raise RuntimeError("planted failure of task 1")
    return sweep.run_task(argv, index, model, settings_id)
