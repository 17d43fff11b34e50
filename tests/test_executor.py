"""The task executor: on one or more local processes and on a Dask cluster; callbacks that add
tasks; a task that raises, kills its process or runs past the time limit is a failed result
(which says why), the others complete."""

import os
import signal
import time

import pytest

from cosim.executor import THREAD_VARIABLES, Result, Task, run_tasks


def square(x):
    return x * x


def slow_square(x):
    time.sleep(0.2)
    return x * x


def environment(name):
    return os.environ.get(name)


def fail(message):
    raise RuntimeError(message)


def die(code):
    os._exit(code)  # the worker process ends at once, as in a crash


def segfault():
    os.kill(os.getpid(), signal.SIGSEGV)  # as a segfault in an FMU


def hang(seconds):
    time.sleep(seconds)  # as an FMU that never returns
    return "woke up"


def collect(tasks, more=None, **where):
    """Run ``tasks``; the results in the order they finished. ``more(result)``: further tasks."""
    done: list[Result] = []

    def on_done(result):
        done.append(result)
        return more(result) if more is not None else None

    run_tasks(tasks, on_done, **where)
    return done


def successors(result):
    """Square again while the value is below 100: 2 -> 4 -> 16 -> 256."""
    return [Task(square, (result.value,))] if result.ok and result.value < 100 else []


def test_one_worker_runs_in_order_in_another_process_and_the_callback_adds_tasks():
    done = collect([Task(square, (2,)), Task(square, (3,)), Task(os.getpid)], successors)
    pid = done[2].value
    assert [r.value for r in done] == [4, 9, pid, 16, 81, 256, 6561]
    assert all(r.ok and r.error == "" for r in done)
    assert done[0].task == Task(square, (2,))
    assert pid != os.getpid()  # not in this process: a crash would take the caller down


def test_a_task_that_raises_is_a_failed_result_serially_and_on_processes():
    for where in ({"workers": 1}, {"workers": 2}):
        done = collect([Task(fail, ("planted",)), Task(square, (5,))], **where)
        failed = [r for r in done if not r.ok]
        assert len(done) == 2 and len(failed) == 1, where
        assert failed[0].error == "RuntimeError: planted" and failed[0].value is None
        assert [r.value for r in done if r.ok] == [25]


def test_processes_run_every_task_with_one_blas_thread_and_added_tasks(monkeypatch):
    for name in THREAD_VARIABLES:  # as in a fresh process (an earlier pool may have set them)
        monkeypatch.delenv(name, raising=False)
    done = collect([Task(square, (2,)), Task(square, (3,)), Task(environment, ("OMP_NUM_THREADS",))],
                   lambda r: successors(r) if isinstance(r.value, int) else [], workers=2)
    assert all(r.ok for r in done)
    assert sorted(r.value for r in done if isinstance(r.value, int)) == [4, 9, 16, 81, 256, 6561]
    assert [r.value for r in done if isinstance(r.value, str)] == ["1"]


def test_a_task_that_kills_its_worker_process_fails_alone():
    """The task running beside it completes, and so do those queued after it (on a new process:
    the slow tasks keep the queue full until the death is seen)."""
    tasks = [Task(die, (1,))] + [Task(slow_square, (x,)) for x in (2, 3, 4, 5)]
    done = collect(tasks, workers=2)
    assert len(done) == 5
    failed = [r for r in done if not r.ok]
    assert [r.task for r in failed] == [Task(die, (1,))]
    assert failed[0].error == "crashed: exit status 1"
    assert sorted(r.value for r in done if r.ok) == [4, 9, 16, 25]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_crash_or_a_hang_fails_alone_and_says_why(workers):
    """A segfault and a task past the time limit, with 1 worker and with 2: the others complete
    (those after them on a new process) and each error names the signal or the limit."""
    tasks = [Task(segfault), Task(hang, (60,)), Task(square, (3,)), Task(hang, (0.1,))]
    started = time.monotonic()
    done = collect(tasks, workers=workers, timeout_s=1.5)
    assert time.monotonic() - started < 20
    by = {r.task: r for r in done}
    assert len(done) == 4
    assert by[Task(segfault)].error == "crashed: signal 11 (SIGSEGV)"
    assert by[Task(hang, (60,))].error == "timed out after 1.5 s"
    assert by[Task(square, (3,))].value == 9 and by[Task(hang, (0.1,))].value == "woke up"


def test_dask_cluster_runs_adds_and_isolates_crashes_and_hangs():
    """On Dask each task runs in a child of the Dask worker: a crash or a hang fails that task
    alone (the Dask workers live on), with the same errors as on local processes."""
    pytest.importorskip("dask")
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        done = collect([Task(square, (2,)), Task(die, (1,)), Task(fail, ("planted",)),
                        Task(segfault), Task(hang, (60,))],
                       successors, scheduler=cluster.scheduler_address, timeout_s=3.0)
    by = {r.task: r for r in done}
    assert len(done) == 7
    assert [by[Task(square, (x,))].value for x in (2, 4, 16)] == [4, 16, 256]
    assert by[Task(die, (1,))].error == "crashed: exit status 1"
    assert by[Task(fail, ("planted",))].error == "RuntimeError: planted"
    assert by[Task(segfault)].error == "crashed: signal 11 (SIGSEGV)"
    assert by[Task(hang, (60,))].error == "timed out after 3 s"
