import os

# Timing-free tests, but keep BLAS from oversubscribing the two CI cores.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

if os.environ.get("PYTEST_XDIST_WORKER"):
    # the workers share the cores: one thread each for the compiled kernels (the tests
    # of the parallel kernels ask for more where they compare thread counts)
    from phasetumour.core.parallel import set_threads

    set_threads(1)
