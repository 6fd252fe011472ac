# Dask settings for a walking study's cluster (hybrid_walk.studies.DASK_STUDY_CONFIG):
#   DASK_CONFIG=examples/dask-study.yaml dask scheduler --host 0.0.0.0 --port 8786
#   DASK_CONFIG=examples/dask-study.yaml dask worker tcp://SCHEDULER:8786 --nworkers 4 --nthreads 1
# A run holds the GIL for seconds; each wake-up of a worker's other threads takes it away.
distributed:
  scheduler:
    worker-saturation: 1.0  # one run per worker thread at a time (runs end at unequal times)
  worker:
    profile:
      enabled: false  # no stack sample every 10 ms taking the GIL from the run
    memory:
      monitor-interval: 1s  # spill/pause/terminate checks, Dask's 100 ms
  admin:
    tick:
      interval: 1s  # the event loop's health check, Dask's 20 ms (50 GIL hand-overs a second)
    system-monitor:
      interval: 2s  # CPU/memory/network samples for the dashboard, Dask's 500 ms
  nanny:
    pre-spawn-environ:
      MALLOC_TRIM_THRESHOLD_: null  # unset: glibc's adaptive trim threshold, not Dask's 64 KiB
