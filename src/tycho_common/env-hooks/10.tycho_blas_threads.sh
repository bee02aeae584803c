# One BLAS thread per process unless the user chose otherwise. Every node works on small matrices,
# and on a machine whose cores the nodes keep busy a BLAS worker thread waits to be scheduled while
# its caller waits for it: the simulator took 217 ms instead of 26 ms per frame so (docs/pipeline.md).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
export MKL_NUM_THREADS="${MKL_NUM_THREADS:-1}"
