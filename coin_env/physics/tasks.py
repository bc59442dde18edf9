"""Thread tasks handed out while the threads run, from a counter they share.

numba's parallel loop splits its iterations among the threads before they start (OpenMP's
``omp for`` without a schedule, and the workqueue, give each thread one equal run; numba
issue #2556). On a shared machine one thread is often slowed for a while, and the other
then waits for it at the end of the loop. The batch kernels instead run a parallel loop of
workers (``n_workers``), and each worker takes the next unclaimed task (``next_task``: an
atomic fetch-and-add on the shared counter) until none is left, so a slowed thread simply
runs fewer tasks. There are more workers than threads, so the split works for any thread
count without asking for it (``numba.get_num_threads()`` in compiled code stops numba
caching it): a thread's first worker runs until the tasks are all claimed, and its others
then find none. Which thread runs a task changes nothing in it: a task's tosses and their
results are the same whoever runs them.
"""

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def _fetch_add(typingctx, counter):
    """counter[0] += 1 as one atomic operation; returns the value before."""
    if not (isinstance(counter, types.Array) and counter.ndim == 1
            and counter.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary,
                                       [context.get_constant(types.intp, 0)])
        return builder.atomic_rmw("add", ptr, context.get_constant(types.int64, 1), "seq_cst")

    return types.int64(counter), codegen


@njit(cache=True)
def new_counter():
    """The shared task counter of one parallel loop: the next task to hand out, 0."""
    return np.zeros(1, np.int64)


@njit(cache=True, inline="always")
def next_task(counter):
    """Claim the next task: its index (0, 1, 2, ... across all threads, each once)."""
    return _fetch_add(counter)


WORKERS = 256      # workers of a parallel loop at most: threads beyond them would stay idle


@njit(cache=True)
def n_workers(n_tasks):
    """Workers of a parallel loop over ``n_tasks`` tasks: WORKERS, or one per task if fewer."""
    return max(1, min(WORKERS, n_tasks))
