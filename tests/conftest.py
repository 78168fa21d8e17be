import os

# Timing-free tests, but keep BLAS from oversubscribing the two CI cores.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
