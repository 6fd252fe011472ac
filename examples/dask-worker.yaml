# Dask settings for the workers of a walking study (hybrid_walk.studies.DASK_WORKER_CONFIG):
#   DASK_CONFIG=examples/dask-worker.yaml dask worker tcp://SCHEDULER:8786 --nworkers 4 --nthreads 1
distributed:
  worker:
    profile:
      enabled: false  # no stack sample every 10 ms taking the GIL from the run
  nanny:
    pre-spawn-environ:
      MALLOC_TRIM_THRESHOLD_: null  # unset: glibc's adaptive trim threshold, not Dask's 64 KiB
